"""The critics' TD updates of a generation's windows, run as those windows come in.

The robust protocol runs the next generation's windows ahead, during this generation's race
(``robust_protocol._WorkAhead``). Their TD updates need only their transitions, in task
order, and the critics as this generation leaves them. :class:`StreamingLearner` runs them
on copies of those critics in a driver thread, window by window as the results come in. The
next generation adopts the copies when its windows are the same tasks, instead of learning
them again after its windows are in: the windows after those can start sooner. Nothing
changes a result: the same updates in the same order on the same starting critics.
"""

from __future__ import annotations

import threading
import time


class StreamingLearner:
    """TD updates of N windows, on ``critics`` (copies the caller hands over), in task order
    as :meth:`feed` hands in their results, in a daemon thread.

    ``learn(critic, transitions)`` is the run's TD update; ``agents[n]`` is the agent whose
    critic learns from window n; ``keys[n]`` is window n's ``task_key``, by which the next
    generation checks that its windows are these."""

    def __init__(self, learn, critics: dict, agents: list[str], keys: list) -> None:
        self.learn, self.critics = learn, critics
        self.agents, self.keys = list(agents), tuple(keys)
        self.error: BaseException | None = None
        self.learning_s = 0.0
        self.fed = 0
        """Windows handed in so far."""
        self._results: dict = {}
        self._next = 0
        self._cancelled = False
        self._ready = threading.Condition()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def feed(self, n: int, result) -> None:
        """Hand in window n's result (once is enough; again, or after it was learned, is
        ignored)."""
        with self._ready:
            if n >= self._next and n not in self._results:
                self._results[n] = result
                self.fed += 1
                self._ready.notify()

    def _run(self) -> None:
        try:
            for n in range(len(self.keys)):
                with self._ready:
                    while n not in self._results and not self._cancelled:
                        self._ready.wait()
                    if self._cancelled:
                        return
                    result = self._results.pop(n)
                t0 = time.perf_counter()
                agent = self.agents[n]
                self.learn(self.critics[agent], result.agents[agent].transitions)
                self.learning_s += time.perf_counter() - t0
                with self._ready:
                    self._next = n + 1
        except BaseException as error:  # handed to join(), on the caller's thread
            self.error = error

    @property
    def done(self) -> bool:
        """Whether every window has been learned (``join`` then returns at once)."""
        return not self._thread.is_alive()

    def join(self) -> float:
        """Wait until every window is fed and learned; the seconds spent learning; the
        learning's exception re-raised here."""
        self._thread.join()
        if self.error is not None:
            raise self.error
        if self._next < len(self.keys):
            raise RuntimeError("StreamingLearner.join() after cancel(), before its last window")
        return self.learning_s

    def cancel(self) -> None:
        """Stop at the next window not yet fed (the copies are then of no use)."""
        with self._ready:
            self._cancelled = True
            self._ready.notify()


class Adopted:
    """A learner whose copies become the generation's critics when it is joined: what the
    protocol joins in place of learning the windows itself."""

    def __init__(self, learner, critics: dict) -> None:
        self.learner, self.critics = learner, critics

    @property
    def done(self) -> bool:
        """Whether the learner has learned every window."""
        return self.learner.done

    def join(self) -> float:
        """Wait for the learner, then put its critics in the generation's (by agent)."""
        duration = self.learner.join()
        self.critics.update(self.learner.critics)
        return duration
