"""Pools that record and replay: the scaling model's instruments
(``benchmarks/pool_scaling_model.py``).

- :class:`RecordingPool` wraps a real pool and keeps every task's result by :func:`task_key`;
- :class:`SimulatedPool` serves those results to the real training code on N virtual
  workers, advancing a virtual clock as the real pool would schedule the tasks (``map``:
  chunks on demand; ``stream``: IN_FLIGHT tasks per actor, first queued first served,
  queued tasks of a dropped candidate removed), with the driver's work beside the pool
  (``beside``, ``learner``) timed for real and kept off the clock.
"""

from __future__ import annotations

import dataclasses
import hashlib
import heapq
import pickle
import statistics
import time

from biped_marl.workers.pool.task_streams import IN_FLIGHT, TaskQueue


def task_key(task: tuple) -> bytes:
    """A task's identity without its ``index`` (a race task's index counts the tasks still
    pending, which depends on the pool; its result does not)."""
    name, kwargs = task
    rest = {k: v for k, v in kwargs.items() if k != "index"}
    return hashlib.sha256(pickle.dumps((name, sorted(rest.items())))).digest()


def _with_index(result, task: tuple):
    return dataclasses.replace(result, index=task[1]["index"])


class RecordingPool:
    """A real pool that keeps every result by :func:`task_key` (in memory only)."""

    def __init__(self, pool) -> None:
        self.pool, self.results = pool, {}
        self.size, self.events = pool.size, pool.events

    def map(self, tasks: list, on_result=None) -> list:
        results = self.pool.map(tasks, on_result=on_result)
        for task, result in zip(tasks, results):
            self.results[task_key(task)] = result
        return results

    def stream(self):
        return _RecordingStream(self.pool.stream(), self.results)

    def worker_platforms(self) -> list:
        return self.pool.worker_platforms()


class _RecordingStream:
    def __init__(self, stream, results: dict) -> None:
        self.stream, self.results, self.tasks = stream, results, {}

    def __enter__(self):
        self.stream.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.stream.__exit__(*exc)

    def put(self, key, task: tuple) -> None:
        self.tasks[key] = task
        self.stream.put(key, task)

    def put_background(self, key, task: tuple) -> None:
        self.tasks[key] = task
        self.stream.put_background(key, task)

    @property
    def background_results(self) -> dict:
        out = self.stream.background_results
        for key, result in out.items():
            self.results[task_key(self.tasks[key])] = result
        return out

    def drop(self, unwanted) -> int:
        return self.stream.drop(unwanted)

    @property
    def pending(self) -> int:
        return self.stream.pending

    def next(self) -> tuple:
        key, result = self.stream.next()
        self.results[task_key(self.tasks[key])] = result
        return key, result


class SimulatedPool:
    """N virtual workers serving recorded results on a virtual clock (module doc, step 2).

    ``clock`` is virtual seconds: the driver's real time between pool calls plus the
    simulated time of each call; ``split`` says where it went."""

    def __init__(self, workers: int, results: dict) -> None:
        self.size, self.results, self.events = workers, results, []
        self.clock = 0.0
        self.split = {"windows_s": 0.0, "race_s": 0.0, "driver_s": 0.0}
        self.estimated_walks = 0
        self.arrival = None  # inside a map's on_result: the virtual time the result came in
        self._left = time.perf_counter()

    def enter(self) -> None:
        """Count the driver's real time since the last pool call."""
        driver = time.perf_counter() - self._left
        self.clock += driver
        self.split["driver_s"] += driver

    def leave(self) -> None:
        self._left = time.perf_counter()

    def map(self, tasks: list, on_result=None) -> list:
        self.enter()
        n = len(tasks)
        per_call = max(1, n // (IN_FLIGHT * 4 * self.size))
        free = [0.0] * self.size
        results = [_with_index(self.results[task_key(t)], t) for t in tasks]
        finished = []  # (finish, first index, last index + 1) of each chunk
        for start in range(0, n, per_call):  # on demand: the first free worker takes it
            chunk = results[start:start + per_call]
            end = heapq.heappop(free) + sum(r.compute_s for r in chunk)
            heapq.heappush(free, end)
            finished.append((end, start, min(start + per_call, n)))
        makespan = max(free)
        for end, first, last in sorted(finished) if on_result is not None else ():
            self.arrival = self.clock + end  # when the chunk's results come in
            for i in range(first, last):
                on_result(i, results[i])
        self.arrival = None
        self.clock += makespan
        self.split["windows_s"] += makespan
        self.leave()
        return results

    def stream(self) -> "SimulatedStream":
        return SimulatedStream(self)

    def beside(self, work) -> "_SimulatedBeside":
        """The driver's work beside the pool (the critics' TD updates beside the race): run
        now, its real time kept off the clock, and counted at ``join()`` only where it
        outlasts what the pool did meanwhile."""
        self.enter()
        started = self.clock
        t0 = time.perf_counter()
        work()
        duration = time.perf_counter() - t0
        self.leave()
        return _SimulatedBeside(self, started, duration)

    def learner(self, learn, critics: dict, agents: list, keys: list) -> "_SimulatedLearner":
        """The TD updates of windows as they come in (``StreamingLearner``'s interface): each
        window is learned when it is fed, its real time kept off the clock, and the updates
        end on the virtual clock one after the other from when each window came in."""
        return _SimulatedLearner(self, learn, critics, agents, keys)

    def worker_platforms(self) -> list:
        return []


class _SimulatedLearner:
    def __init__(self, pool: SimulatedPool, learn, critics: dict, agents: list,
                 keys: list) -> None:
        self.pool, self.learn, self.critics = pool, learn, critics
        self.agents, self.keys = list(agents), tuple(keys)
        self.finish, self.learning_s, self.fed = 0.0, 0.0, 0
        self._next, self._waiting = 0, {}

    def feed(self, n: int, result) -> None:
        if n < self._next or n in self._waiting:
            return
        self._waiting[n] = result
        self.fed += 1
        inside = self.pool.arrival is not None  # a map's on_result: its time is off the clock
        if not inside:
            self.pool.enter()
        now = self.pool.arrival if inside else self.pool.clock
        while self._next in self._waiting:
            r, agent = self._waiting.pop(self._next), self.agents[self._next]
            t0 = time.perf_counter()
            self.learn(self.critics[agent], r.agents[agent].transitions)
            duration = time.perf_counter() - t0
            self.learning_s += duration
            self.finish = max(self.finish, now) + duration
            self._next += 1
        if not inside:
            self.pool.leave()

    @property
    def done(self) -> bool:
        return self._next == len(self.keys) and self.pool.clock >= self.finish

    def join(self) -> float:
        if self._next < len(self.keys):
            raise RuntimeError("the simulated learner was joined before its last window")
        self.pool.enter()
        if self.finish > self.pool.clock:  # the driver's learning outlasted the pool's work
            self.pool.split["driver_s"] += self.finish - self.pool.clock
            self.pool.clock = self.finish
        self.pool.leave()
        return self.learning_s

    def cancel(self) -> None:
        self._waiting = {}


class _SimulatedBeside:
    def __init__(self, pool: SimulatedPool, started: float, duration: float) -> None:
        self.pool, self.started, self.duration = pool, started, duration

    @property
    def done(self) -> bool:
        """Whether the work has ended by the virtual clock."""
        return self.pool.clock >= self.started + self.duration

    def join(self) -> float:
        self.pool.enter()
        end = self.started + self.duration
        if end > self.pool.clock:  # the driver's work outlasted the pool's
            self.pool.split["driver_s"] += end - self.pool.clock
            self.pool.clock = end
        self.pool.leave()
        return self.duration


class SimulatedStream(TaskQueue):
    """The TaskStream's scheduling on the pool's virtual clock: each actor holds at most
    IN_FLIGHT tasks and runs them in order; ``next`` returns the first to finish."""

    def __init__(self, pool: SimulatedPool) -> None:
        self.pool = pool
        self.queue: list = []
        self.background: list = []
        self.background_results: dict = {}
        self.running: list = []  # (finish, order, actor, key, task, background)
        self.actor_free = [0.0] * pool.size
        self.load = [0] * pool.size
        self.started_at = None
        self._order = 0
        self._seen: list = []

    def __enter__(self) -> "SimulatedStream":
        self.pool.enter()
        self.started_at = self.pool.clock
        self.pool.leave()
        return self

    def __exit__(self, *exc) -> None:
        self.pool.enter()
        self.queue, self.background = [], []
        if self.running:  # close() waits for what is running, keeping background results
            self.pool.clock = max(self.pool.clock, max(r[0] for r in self.running))
            for *_, key, task, background in self.running:
                result = self.pool.results.get(task_key(task))
                if background and result is not None:
                    self.background_results[key] = _with_index(result, task)
        self.pool.split["race_s"] += self.pool.clock - self.started_at
        self.running = []
        self.pool.leave()

    @property
    def pending(self) -> int:
        return len(self.queue) + sum(not r[5] for r in self.running)

    def put(self, key, task: tuple) -> None:
        self.pool.enter()
        self.queue.append((key, task))
        self._fill()
        self.pool.leave()

    def _duration(self, task: tuple) -> float:
        result = self.pool.results.get(task_key(task))
        if result is not None:
            self._seen.append(result.compute_s)
            return result.compute_s
        self.pool.estimated_walks += 1
        return statistics.median(self._seen) if self._seen else 0.0

    def _fill(self) -> None:
        now = self.pool.clock
        for queue, background in ((self.queue, False), (self.background, True)):
            for level in range(IN_FLIGHT):  # as TaskStream._fill: idle actors first
                for actor in range(self.pool.size):
                    if queue and self.load[actor] <= level:
                        key, task = queue.pop(0)
                        start = max(now, self.actor_free[actor])
                        self.actor_free[actor] = start + self._duration(task)
                        self._order += 1
                        self.running.append((self.actor_free[actor], self._order, actor,
                                             key, task, background))
                        self.load[actor] += 1

    def put_background(self, key, task: tuple) -> None:
        self.pool.enter()
        self.background.append((key, task))
        self._fill()
        self.pool.leave()

    def next(self) -> tuple:
        self.pool.enter()
        if not self.pending:
            raise RuntimeError("SimulatedStream.next() with no task queued or running")
        while True:
            self.running.sort(key=lambda r: (r[0], r[1]))
            finish, _, actor, key, task, background = self.running.pop(0)
            self.pool.clock = max(self.pool.clock, finish)
            self.load[actor] -= 1
            self._fill()
            result = self.pool.results.get(task_key(task))
            result = None if result is None else _with_index(result, task)
            if not background:
                break
            if result is not None:
                self.background_results[key] = result
        self.pool.leave()
        return key, result
