"""Task streams: tasks handed to a pool's idle actors one at a time, results taken as they
arrive under the key each was put with (``TaskStream``), and the same interface on a plain
``map`` function (``SequentialStream``). Also the pool's waiting: a wait for results that
wakes to honour a deferred Ctrl-C and gives up, with an error naming what it waited for,
after a stall.

Like the pool, the streams know tasks only as (function name, keyword arguments).
"""

from __future__ import annotations

IN_FLIGHT = 2
"""Chunks queued on each actor at once: one running, one ready to start."""
POLL_S = 0.5
"""How often a wait for results wakes to check for a deferred Ctrl-C (s)."""
STALL_S = 900.0
"""Longest wait for any result (s): longer, and the pool gives up with an error naming what
it waited for (a run stays resumable from its last checkpoint). A chunk of 120 s walks takes
seconds; only a cluster that lost the CPUs the actors need waits this long."""
RESUBMITS = 10
"""How often one chunk is handed out again after its actor became unavailable (a lost node,
an actor restarting elsewhere), on top of Ray's own task retries."""
RESUBMIT_PAUSE_S = 1.0
"""Pause before a chunk is handed out again (s): time for Ray to restart the actor."""
_interrupt = {"requested": False}


def defer_interrupts() -> None:
    """Make Ctrl-C (SIGINT) raise KeyboardInterrupt only between Ray calls of the pool, never
    inside one: a KeyboardInterrupt raised inside a Ray call could leave Ray unable to shut
    down. A second Ctrl-C interrupts at once. For the CLIs' main thread."""
    import signal

    def handler(signum, frame):
        _interrupt["requested"] = True
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a second one: at once

    signal.signal(signal.SIGINT, handler)


def _check_interrupt() -> None:
    if _interrupt["requested"]:
        _interrupt["requested"] = False
        raise KeyboardInterrupt


def _wait_one(refs: list, stall_s: float | None = None) -> list:
    """The first of ``refs`` to finish; RuntimeError naming the wait after ``stall_s``."""
    import time

    import ray

    limit = STALL_S if stall_s is None else stall_s
    started = time.monotonic()
    while True:
        _check_interrupt()
        ready, _ = ray.wait(refs, num_returns=1, timeout=POLL_S)
        if ready:
            return ready
        if time.monotonic() - started > limit:
            raise RuntimeError(
                f"the worker pool waited {limit:.0f} s for any of {len(refs)} pending task "
                f"chunks and none finished: the cluster has likely lost the CPUs its actors "
                f"need (a node left and none replaced it). The last finished generation is "
                f"checkpointed; continue with --resume once the cluster has the CPUs")


def _unavailable_errors() -> tuple:
    """The Ray errors after which a chunk is handed out again: its actor is restarting or
    its node is gone."""
    import ray.exceptions as e

    return tuple(getattr(e, n) for n in ("ActorUnavailableError", "RayActorError",
                                         "NodeDiedError") if hasattr(e, n))


class TaskQueue:
    """The queue both streams share: (key, task) pairs, first in first out; and the
    background queue, served only when the queue is empty."""

    queue: list
    background: list
    """Background (key, task) pairs: work for later that fills idle actors (the next
    generation's windows during the race). Their results never come out of ``next``; they
    land in ``background_results`` (key -> result) as they finish, and on a normal exit
    those still running are waited for and kept, those not started dropped."""
    background_results: dict

    def put_background(self, key, task: tuple[str, dict]) -> None:
        """Queue one background task under ``key`` (the class doc)."""
        self.background.append((key, task))
        self._fill()

    def _fill(self) -> None:
        """Hand out queued tasks (a stream without actors runs them on ``next``)."""

    def drop(self, unwanted) -> int:
        """Remove the queued tasks whose key satisfies ``unwanted(key)``; return how many."""
        before = len(self.queue)
        self.queue = [(k, t) for k, t in self.queue if not unwanted(k)]
        return before - len(self.queue)


class TaskStream(TaskQueue):
    """Tasks handed to idle actors one at a time, first queued first served; results are
    taken as they arrive, each with the key it was put with.

    For work whose next tasks depend on earlier results (the validation race): the caller
    may queue tasks it might not need and :meth:`drop` them while still queued. Whatever
    the caller decides must depend on the results, never on their arrival order. On a
    normal exit the stream waits for the tasks still running, so the actors are free
    afterwards; on an exception (Ctrl-C included) it waits for nothing.
    """

    def __init__(self, actors: list) -> None:
        self.actors = list(actors)
        self.queue: list = []  # (key, task), first in first out
        self.background: list = []  # (key, task), served when the queue is empty
        self.background_results: dict = {}
        self.running: dict = {}  # ray ref -> (key, actor, task, times handed out again, bg)
        self.load = {id(a): 0 for a in self.actors}

    def __enter__(self) -> "TaskStream":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:  # an error or Ctrl-C: wait for nothing; the pool's close kills the actors
            self.queue, self.background, self.running = [], [], {}

    def put(self, key, task: tuple[str, dict]) -> None:
        """Queue one (function name, kwargs) task under ``key``."""
        self.queue.append((key, task))
        self._fill()

    @property
    def pending(self) -> int:
        """Tasks queued or running (background ones not counted)."""
        return len(self.queue) + sum(not r[4] for r in self.running.values())

    def next(self) -> tuple:
        """Wait for the next finished task; return (key, result)."""
        if not self.pending:
            raise RuntimeError("TaskStream.next() with no task queued or running")
        while True:
            key, result, background = self._take()
            if not background:
                return key, result
            self.background_results[key] = result

    def _take(self) -> tuple:
        """The next finished task, of either queue: (key, result, whether background)."""
        import ray

        while True:
            ready = _wait_one(list(self.running))
            key, actor, task, tries, background = self.running.pop(ready[0])
            try:
                result = ray.get(ready[0])[0]
                break
            except _unavailable_errors() as error:  # a lost node or a restarting actor
                if tries >= RESUBMITS:
                    raise RuntimeError(f"a task failed {RESUBMITS} times on unavailable "
                                       f"actors; last error: {error}") from error
                import time
                time.sleep(RESUBMIT_PAUSE_S)
                self.running[actor.run.remote([task])] = (key, actor, task, tries + 1,
                                                          background)
        self.load[id(actor)] -= 1
        self._fill()
        return key, result, background

    def _fill(self) -> None:
        """Hand queued tasks out: first one to every idle actor, then the second slots (so
        tasks put one at a time spread over the pool instead of filling the first actor)."""
        for queue, background in ((self.queue, False), (self.background, True)):
            for level in range(IN_FLIGHT):
                for actor in self.actors:
                    if queue and self.load[id(actor)] <= level:
                        key, task = queue.pop(0)
                        self.running[actor.run.remote([task])] = (key, actor, task, 0,
                                                                  background)
                        self.load[id(actor)] += 1

    def close(self) -> None:
        """Drop what is queued and wait for what is running, keeping the background
        results (one whose actor was lost is left for its owner to compute again)."""
        import ray

        self.queue, self.background = [], []
        if self.running:
            refs = list(self.running)
            ray.wait(refs, num_returns=len(refs))
            for ref in refs:
                key, _, _, _, background = self.running[ref]
                if background:
                    try:
                        self.background_results[key] = ray.get(ref)[0]
                    except _unavailable_errors():
                        pass
            self.running = {}


class SequentialStream(TaskQueue):
    """The :class:`TaskStream` interface on a plain ``map(tasks) -> results`` function: each
    :meth:`next` runs the first queued task alone (for contexts without a pool's actors)."""

    def __init__(self, run_tasks) -> None:
        self.run_tasks = run_tasks
        self.queue: list = []  # (key, task), first in first out
        self.background: list = []  # never run: without actors nothing is idle
        self.background_results: dict = {}

    def __enter__(self) -> "SequentialStream":
        return self

    def __exit__(self, *exc) -> None:
        self.queue, self.background = [], []

    def put(self, key, task: tuple[str, dict]) -> None:
        """Queue one (function name, kwargs) task under ``key``."""
        self.queue.append((key, task))

    def _fill(self) -> None:
        """Nothing to hand out: tasks run one at a time on ``next``."""

    @property
    def pending(self) -> int:
        """Tasks queued."""
        return len(self.queue)

    def next(self) -> tuple:
        """Run the first queued task; return (key, result)."""
        if not self.queue:
            raise RuntimeError("SequentialStream.next() with no task queued")
        key, task = self.queue.pop(0)
        return key, self.run_tasks([task])[0]
