"""Pool scaling: the same GA generation with 1 and then 2 workers, in one run.

A generation here is the GA evaluation of the whole population (the rollouts), the critics'
TD learning and the breeding; the champion trial that follows it is timed apart (it is one
task and cannot be split). Prints the speedup of the rollouts (goal ≥ 1.85×) and of the
generation (goal ≥ 1.7×), and where a generation's time goes, Ray overhead included (the
rollout wall time minus the workers' own compute time over the number of workers).
Run: ``python benchmarks/pool_scaling.py [--population 100 --window-s 2.4]``.
"""

from __future__ import annotations

import argparse
import tempfile

from biped_marl.workers.training.config import train_config
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.trainer import Trainer


def one_generation(workers: int, population: int, window_s: float) -> dict:
    """Time generation 1 (after a warm-up generation 0) with ``workers`` actors."""
    with tempfile.TemporaryDirectory() as out:
        config = train_config(agent_type="gafrl-c", protocol="paper", seed=0, workers=workers,
                              population=population, window_s=window_s, out=out,
                              max_walk_time_s=2.0)
        with WorkerPool(config.env_config_dict(), workers=workers) as pool:
            trainer = Trainer(config, pool, progress=False)
            state = trainer._initial_state()
            trainer._ga_iteration(state)  # warm-up: actor start, plan caches
            state.generation += 1
            timing = trainer._ga_iteration(state)
    timing["generation_s"] = timing["rollout_s"] + timing["critic_update_s"] + timing["ga_s"]
    timing["ray_overhead_s"] = timing["rollout_s"] - timing["rollout_compute_s"] / workers
    return timing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--window-s", type=float, default=2.4)
    args = parser.parse_args()
    one = one_generation(1, args.population, args.window_s)
    two = one_generation(2, args.population, args.window_s)
    print(f"population {args.population}, window {args.window_s} s")
    for name, t in (("1 worker ", one), ("2 workers", two)):
        print(f"{name}: generation {t['generation_s']:6.2f} s = rollouts {t['rollout_s']:6.2f} s "
              f"(Ray overhead {t['ray_overhead_s']:5.2f} s) + critic updates "
              f"{t['critic_update_s']:5.2f} s + GA {t['ga_s']:5.3f} s; champion trial "
              f"{t['champion_s']:5.2f} s")
    print(f"speedup, rollouts:   {one['rollout_s'] / two['rollout_s']:.2f}x   (goal >= 1.85x)")
    print(f"speedup, generation: {one['generation_s'] / two['generation_s']:.2f}x   "
          "(goal >= 1.7x)")


if __name__ == "__main__":
    main()
