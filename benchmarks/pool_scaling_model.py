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
import tempfile
import time

from biped_marl.workers.training.config import TrainConfig, train_config
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.pool.scaling import sized_for
from biped_marl.workers.pool.simulated import RecordingPool, SimulatedPool, task_key  # noqa: F401
from biped_marl.workers.training.trainer import Trainer

WORKER_COUNTS = (1, 2, 4, 8, 16, 32, 64)
"""The pool sizes the model predicts."""
EFFICIENCY_GOALS = {"default": {16: 0.8}, "sized": {64: 0.7}}
"""Goal: predicted efficiency (speedup over workers) at these pool sizes, for the default
search and for ``--size-for-workers``."""
TOLERANCE = 0.10
"""Goal: the predicted 1- and 2-worker generation times within this share of the measured."""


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
    report(config, ns.generations, rows, measured, ns.record_workers,
           "sized" if ns.size_for_workers is not None else "default")
    return rows


def report(config: TrainConfig, generations: int, rows: list, measured: dict,
           recorded: int, search: str = "default") -> None:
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
    for n, goal in EFFICIENCY_GOALS[search].items():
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
