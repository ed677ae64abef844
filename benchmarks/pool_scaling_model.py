"""Pool scaling model: measured task durations, the pool's scheduling replayed for 1–64 workers.

1. **Measure.** Real generations of a training config run on a real local Ray pool,
   timed on the driver. The recording run (1 worker, or ``--record-workers``) keeps every
   task's result and its own compute time (``RolloutResult.compute_s``): window rollouts
   and validation walks. With ``--measure`` the same generations also run on 1 and 2
   workers, the times the model is checked against. The driver's own work between the
   pool calls (critic TD updates, ranking, the GA) is measured in the replay below.
2. **Replay.** The same generations run again through the real training code
   (``Trainer._ga_iteration``, the real protocol and validation race), on a
   :class:`SimulatedPool` of N virtual workers: a pool call hands out the recorded results and
   advances a virtual clock as the real pool would schedule the tasks (``map``: chunks on
   demand; ``stream``: IN_FLIGHT tasks per actor, first queued first served, queued tasks of
   a dropped candidate removed). Driver time is the replay's real time outside the pool
   calls. A walk the race starts but then drops (never run in the recording, as a 1-worker
   race starts fewer of them) gets the median duration of the stream's recorded walks, and
   is counted.
3. **Report.** Predicted generation time, speedup and efficiency against 1 worker, and
   where the time goes (windows, validation race, driver), for 1, 2, 4, …, 64 workers;
   and the prediction against the measured 1- and 2-worker times (goal: within 10 %).

Run on a machine with nothing else running (the measurement is wall time):

    python benchmarks/pool_scaling_model.py --measure
    python benchmarks/pool_scaling_model.py --size-for-workers 64 --generations 1 --record-workers 2
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import heapq
import pickle
import statistics
import tempfile
import time

from biped_marl.workers.training.config import TrainConfig, train_config
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.pool.task_streams import IN_FLIGHT, TaskQueue
from biped_marl.workers.pool.scaling import sized_for
from biped_marl.workers.training.trainer import Trainer

WORKER_COUNTS = (1, 2, 4, 8, 16, 32, 64)
"""The pool sizes the model predicts."""
EFFICIENCY_GOALS = {16: 0.8, 64: 0.6}
"""Goal: predicted efficiency (speedup over workers) at these pool sizes."""
TOLERANCE = 0.10
"""Goal: the predicted 1- and 2-worker generation times within this share of the measured."""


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

    def map(self, tasks: list) -> list:
        results = self.pool.map(tasks)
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
        self._left = time.perf_counter()

    def enter(self) -> None:
        """Count the driver's real time since the last pool call."""
        driver = time.perf_counter() - self._left
        self.clock += driver
        self.split["driver_s"] += driver

    def leave(self) -> None:
        self._left = time.perf_counter()

    def map(self, tasks: list) -> list:
        self.enter()
        n = len(tasks)
        per_call = max(1, n // (IN_FLIGHT * 4 * self.size))
        free = [0.0] * self.size
        results = [_with_index(self.results[task_key(t)], t) for t in tasks]
        for start in range(0, n, per_call):  # on demand: the first free worker takes it
            chunk = results[start:start + per_call]
            heapq.heappush(free, heapq.heappop(free) + sum(r.compute_s for r in chunk))
        makespan = max(free)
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

    def worker_platforms(self) -> list:
        return []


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


def generation_times(config: TrainConfig, pool, generations: int, clock=None) -> list:
    """Run ``generations`` generations of ``config`` on ``pool``; each one's time (s): wall
    time, or ``clock()`` after each (a simulated pool's virtual clock)."""
    trainer = Trainer(config, pool, progress=False)
    state = trainer._initial_state()
    times = []
    for _ in range(generations):
        t0 = clock() if clock else time.perf_counter()
        trainer._ga_iteration(state)
        state.generation += 1
        times.append((clock() if clock else time.perf_counter()) - t0)
    return times


def simulate(config: TrainConfig, results: dict, generations: int, workers: int) -> dict:
    """The replay of step 2 on ``workers`` virtual workers."""
    pool = SimulatedPool(workers, results)

    def clock() -> float:
        pool.enter()
        pool.leave()
        return pool.clock

    times = generation_times(config, pool, generations, clock)
    return {"workers": workers, "generation_s": sum(times) / generations,
            **{k: v / generations for k, v in pool.split.items()},
            "estimated_walks": pool.estimated_walks}


def measure(config: TrainConfig, generations: int, workers: int,
            record: bool) -> tuple[float, dict]:
    """Mean generation wall time (s) on a real local Ray pool, and the recorded results."""
    with WorkerPool(config.env_config_dict(), workers=workers) as real:
        pool = RecordingPool(real) if record else real
        times = generation_times(config, pool, generations)
    return sum(times) / generations, (pool.results if record else {})


def main(argv: list[str] | None = None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agent", default="gafrl-c")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--generations", type=int, default=2)
    p.add_argument("--population", type=int, default=None, help="None: the protocol's")
    p.add_argument("--scenarios", type=int, default=6)
    p.add_argument("--size-for-workers", type=int, default=None, metavar="N",
                   help="population and scenarios of gafrl-train --size-for-workers N")
    p.add_argument("--record-workers", type=int, default=1,
                   help="workers of the recording run (1: the task durations of a lone "
                        "worker; more: of busy cores, as on a cluster node)")
    p.add_argument("--validation-seeds", type=int, default=16)
    p.add_argument("--window-s", type=float, default=None)
    p.add_argument("--max-walk-time-s", type=float, default=120.0)
    p.add_argument("--measure", action="store_true",
                   help="also measure the 2-worker time and check the model against both")
    ns = p.parse_args(argv)
    if ns.size_for_workers is not None:
        ns.population, ns.scenarios = sized_for(ns.size_for_workers)
    with tempfile.TemporaryDirectory() as out:
        options = {"population": ns.population, "scenarios": ns.scenarios,
                   "validation_seeds": ns.validation_seeds, "window_s": ns.window_s}
        config = train_config(agent_type=ns.agent, seed=ns.seed,
                              max_walk_time_s=ns.max_walk_time_s, out=out,
                              **{k: v for k, v in options.items() if v is not None})
        measured = {}
        wall, results = measure(config, ns.generations, ns.record_workers, record=True)
        measured[ns.record_workers] = wall
        if ns.measure:
            for workers in (1, 2):
                if workers not in measured:
                    measured[workers], _ = measure(config, ns.generations, workers,
                                                   record=False)
        rows = [simulate(config, results, ns.generations, n) for n in WORKER_COUNTS]
    report(config, ns.generations, rows, measured, ns.record_workers)
    return rows


def report(config: TrainConfig, generations: int, rows: list, measured: dict,
           recorded: int) -> None:
    """Print the predictions (module doc, step 3)."""
    base = rows[0]["generation_s"]
    print(f"{config.agent_type}, population {config.options.population}, K {config.options.scenarios}, "
          f"windows {config.options.window_s} s, {config.options.validation_seeds} validation seeds of "
          f"{config.max_walk_time_s} s; mean of {generations} generation(s); task durations "
          f"recorded on {recorded} worker(s)")
    print("workers  generation s  speedup  efficiency   windows s  race s  driver s  "
          "estimated walks")
    for r in rows:
        speedup = base / r["generation_s"]
        print(f"{r['workers']:7d}  {r['generation_s']:12.2f}  {speedup:7.2f}  "
              f"{speedup / r['workers']:10.2f}  {r['windows_s']:10.2f}  {r['race_s']:6.2f}  "
              f"{r['driver_s']:8.2f}  {r['estimated_walks']:15.1f}")
    for n, goal in EFFICIENCY_GOALS.items():
        row = next(r for r in rows if r["workers"] == n)
        efficiency = base / row["generation_s"] / n
        print(f"efficiency at {n} workers: {efficiency:.2f} (goal >= {goal}: "
              f"{'met' if efficiency >= goal else 'NOT met'})")
    for n, wall in sorted(measured.items()):
        predicted = next(r["generation_s"] for r in rows if r["workers"] == n)
        error = predicted / wall - 1
        verdict = "within" if abs(error) <= TOLERANCE else "OUTSIDE"
        print(f"{n} worker(s): measured {wall:.2f} s, predicted {predicted:.2f} s "
              f"({error:+.1%}: {verdict} {TOLERANCE:.0%})")


if __name__ == "__main__":
    main()
