"""Whole-run training throughput against the raw physics floor, measured in the same run.

Runs one fixed training config end to end (robust protocol, generations as long as the
default's: population 20, K = 3 scenarios of 8 s, M = 8 validation seeds of 120 s, then the
held-out evaluation and its references) with 1 and then 2 workers. The floor is bare
``stepSimulation`` replaying one walk's joint targets (``env_throughput.replay_floor``), in
one process, measured in this run. Prints, for each worker count:

- simulated seconds per wall second for the whole run, and its ratio to workers × floor
  (goal >= 0.85 with 2 workers);
- the wall-time split: rollouts, validation walks, critic updates, GA, checkpoint and
  tables, held-out evaluation, and the rest;
- how busy the workers were in the rollouts and in the validation race (their compute time
  over workers × wall time), and a worker's own rate (simulated s per compute s, actors and
  critics included) over the floor.

Run: ``python benchmarks/training_throughput.py [--generations 2 --held-out-seeds 6]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pandas as pd

from env_throughput import env_walk, replay_floor

from biped_marl.env import EnvConfig
from biped_marl.workers.training.config import train_config
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.trainer import Trainer


def floor_rate(sim_seconds: float = 20.0) -> float:
    """Bare stepSimulation rate (simulated s per wall s) of one process."""
    _, targets = env_walk(sim_seconds, EnvConfig().control_hz)
    return replay_floor(targets, EnvConfig().control_hz)


def _held_out_sim_seconds(out: Path, control_hz: int) -> float:
    steps = 0
    for csv in [out / "held_out.csv", *sorted(out.glob("reference_*.csv"))]:
        steps += int(pd.read_csv(csv)["steps"].sum())
    return steps / control_hz


def one_run(workers: int, generations: int, held_out: int, seed: int) -> dict:
    """Train the fixed config with ``workers`` actors; return its figures."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        config = train_config(agent_type="gafrl-c", seed=seed, workers=workers, out=str(out),
                              max_generations=generations, held_out_seeds=held_out,
                              stop_on_success=False)
        with WorkerPool(config.env_config_dict(), workers=workers) as pool:
            trainer = Trainer(config, pool, progress=False)
            t0 = time.perf_counter()
            summary = trainer.run()
            wall = time.perf_counter() - t0
        timings = pd.read_csv(out / "timings.csv")
        held_out_sim = _held_out_sim_seconds(out, config.control_hz)
        generations_csv = (out / "generations.csv").read_bytes()
    t = timings.sum()
    split = trainer.wall_split
    parts = {"rollouts": t["rollout_s"], "validation": t["champion_s"], "GA": t["ga_s"],
             "checkpoint+tables": split["checkpoint_io_s"], "held-out": split["held_out_s"]}
    parts["rest"] = wall - sum(parts.values())
    # the critics' TD updates run beside the validation race: shown, not added to the wall
    parts["critic updates (beside the validation)"] = t["critic_update_s"]
    compute = t["rollout_compute_s"] + t["champion_compute_s"]
    return {"workers": workers, "wall_s": wall, "parts": parts,
            "sim_s": summary["sim_seconds_total"] + held_out_sim,
            "train_sim_s": summary["sim_seconds_total"], "held_out_sim_s": held_out_sim,
            "rollout_busy": t["rollout_compute_s"] / (workers * t["rollout_s"]),
            "validation_busy": t["champion_compute_s"] / (workers * max(t["champion_s"], 1e-9)),
            "worker_rate": summary["sim_seconds_total"] / compute,
            "generations_csv": generations_csv}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=2)
    parser.add_argument("--held-out-seeds", type=int, default=6)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", default="1,2", help="worker counts to run, in order")
    args = parser.parse_args()
    floor = floor_rate()
    print(f"floor (bare stepSimulation, one process): {floor:.1f} sim-s per wall-s")
    runs = [one_run(int(w), args.generations, args.held_out_seeds, args.seed)
            for w in args.workers.split(",")]
    for run in runs:
        w, wall = run["workers"], run["wall_s"]
        rate = run["sim_s"] / wall
        print(f"\n{w} worker{'s' if w > 1 else ''}: {run['sim_s']:.0f} sim-s "
              f"({run['train_sim_s']:.0f} training + {run['held_out_sim_s']:.0f} held-out) "
              f"in {wall:.1f} s = {rate:.1f} sim-s per wall-s; "
              f"ratio to {w} x floor {rate / (w * floor):.3f}"
              + ("   (goal >= 0.85)" if w == 2 else ""))
        print("  wall split: " + ", ".join(
            f"{name} {seconds:.1f} s ({seconds / wall:.0%})"
            for name, seconds in run["parts"].items()))
        print(f"  workers busy: rollouts {run['rollout_busy']:.0%}, validation "
              f"{run['validation_busy']:.0%}; a worker's own rate {run['worker_rate']:.1f} "
              f"sim-s per compute-s = {run['worker_rate'] / floor:.3f} x floor")
    if len({run["generations_csv"] for run in runs}) == 1 and len(runs) > 1:
        print("\ngenerations.csv identical across worker counts")
    elif len(runs) > 1:
        print("\nWARNING: generations.csv differs across worker counts")


if __name__ == "__main__":
    main()
