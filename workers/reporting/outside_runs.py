"""An outside learner's run, walked as every champion is: its snapshots on the held-out seeds.

A learner trained outside the project (``benchmarks/ppo_baseline.py``, or any user's) joins
the learning-curve report by leaving a folder of this shape:

- ``run.json``: ``{"learner": name, "run": {"seed": run seed, ...}}``;
- ``snapshots/index.json``: ``[{"point_s", "iteration", "sim_seconds", "file"}, ...]``, each
  ``file`` a policy.json in ``snapshots/`` (any actor kind of ``biped_marl.agents``) taken
  once the learner had spent ``point_s`` simulated seconds, the last one at the end;
- ``policy.json``: the final policy.

:func:`evaluate_snapshots` walks the final policy on the run seed's held-out seeds and every
earlier snapshot on the first ``CURVE_SEEDS`` of them, with the same seeds, walk length and
quality figures as a GAFRL run, and writes ``held_out.csv``, ``held_out_summary.csv`` (the
policy beside the expert and the law (3, 1), whose walks come from the reference cache) and
``curve.csv``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.training import curve
from biped_marl.workers.evaluation.controllers import INTERFACE_KEYS, load_policy
from biped_marl.workers.evaluation.held_out import (REFERENCES, evaluate_policy,
                                                     reference_policy, reference_rows,
                                                     summarise)

HELD_OUT_SEEDS = 50
"""Held-out seeds the final policy walks (as every robust run's champion)."""
MAX_WALK_S = 120.0
"""Length of each walk (s)."""


def read_outside_run(folder: Path) -> tuple[dict, list[dict]]:
    """(run.json, the snapshot index) of an outside learner's folder; ValueError naming the
    file and what is missing."""
    folder = Path(folder)
    try:
        record = json.loads((folder / "run.json").read_text())
        index = json.loads((folder / "snapshots" / "index.json").read_text())
        record["learner"], int(record["run"]["seed"])
        for entry in index:
            float(entry["point_s"]), float(entry["sim_seconds"]), entry["file"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{folder} is not an outside learner's run folder (run.json with "
                         f"learner and run.seed, snapshots/index.json): {exc!r}") from None
    if not index:
        raise ValueError(f"{folder}/snapshots/index.json lists no snapshot")
    return record, index


def task_env(env: dict) -> dict:
    """A policy's env without its interface keys: the task the references walk."""
    return {k: v for k, v in env.items() if k not in INTERFACE_KEYS}


def evaluate_snapshots(folder: Path, workers: int | None = 2,
                       reference_cache: Path | None = None, address: str | None = None,
                       held_out_seeds: int = HELD_OUT_SEEDS, max_walk_s: float = MAX_WALK_S,
                       in_process: bool = False) -> dict:
    """Walk an outside run's snapshots; write held_out.csv, held_out_summary.csv and
    curve.csv into ``folder``, and the reference cache (default: the folder) and held-out
    count into its run.json. ``in_process`` walks in this process, without Ray (tests).
    Returns the summary rows and the curve."""
    from biped_marl.workers.pool.ray_pool import InProcessPool, WorkerPool

    def pool(env: dict):
        return InProcessPool(env) if in_process else \
            WorkerPool(env, workers=workers, address=address)

    folder = Path(folder)
    record, index = read_outside_run(folder)
    seed = int(record["run"]["seed"])
    policy = load_policy(folder / "policy.json")
    cache = Path(reference_cache) if reference_cache is not None else folder
    count = curve.curve_seed_count(held_out_seeds)
    rows = []
    with pool(policy["env"]) as walkers:
        held_out = evaluate_policy(walkers, policy, seed, held_out_seeds, max_walk_s)
        for entry in index[:-1]:
            snap = load_policy(folder / "snapshots" / entry["file"])
            rows.append(curve.curve_row(entry["point_s"], entry.get("iteration", 0),
                                        entry["sim_seconds"], evaluate_policy(
                                            walkers, snap, seed, count, max_walk_s)))
    last = index[-1]
    rows.append(curve.curve_row(last["point_s"], last.get("iteration", 0),
                                last["sim_seconds"], held_out[:count]))
    env = task_env(policy["env"])
    controllers = [summarise("champion", held_out, policy)]
    with pool(env) as walkers:
        for name in REFERENCES:
            walked = reference_rows(walkers, name, env, seed, held_out_seeds, max_walk_s, cache)
            controllers.append(summarise(name, walked, reference_policy(name, env)))
    artifacts.write_table(folder / "held_out.csv",
                          [{k: v for k, v in r.items() if k != "trace"} for r in held_out])
    artifacts.write_table(folder / "held_out_summary.csv", controllers)
    artifacts.write_table(folder / curve.CURVE_FILE, rows, curve.CURVE_COLUMNS)
    record["reference_cache"] = os.path.relpath(cache, folder)
    record["held_out_seeds"] = held_out_seeds
    artifacts.atomic_write(folder / "run.json", json.dumps(record, indent=2) + "\n")
    return {"controllers": controllers, "curve": rows}


def curve_identity(folder: Path) -> dict | None:
    """What the learning-curve report needs of an outside run folder (learner, run seed,
    reference cache and held-out seed count), or None when ``folder`` holds no run.json."""
    path = Path(folder) / "run.json"
    if not path.exists():
        return None
    record, _ = read_outside_run(folder)
    if "reference_cache" not in record:
        raise ValueError(f"{folder} has not been walked yet: run its evaluation "
                         f"(benchmarks/ppo_baseline.py --evaluate-only --out {folder})")
    return {"learner": record["learner"], "seed": int(record["run"]["seed"]),
            "reference_cache": Path(folder) / record["reference_cache"],
            "held_out_seeds": int(record["held_out_seeds"])}
