"""How hard is each run seed's validation set? An instrument for the success test.

The robust protocol's success test asks the champion to walk 120 s on all M validation seeds
of its run seed. If a set holds a seed that no reasonable controller walks, the run cannot
succeed and the validation record understates the champion. This walks the two references
(the untrained expert and the linear law (3, 1)) on each run seed's M validation seeds, and
reads, from every ``--run`` folder's checkpoint, which share of the candidates it validated
on all M seeds walked each one. It prints one row per (run seed, validation seed index) and
a summary per run seed beside the references' held-out rates (from the reference cache),
with the run seed's held-out seeds counted by how many of the runs' champions walk them
("n:count", from each run's held_out.csv).

    python experiments/validation_seeds.py --run-seeds 0,1 \\
        --runs "results/learning/partner-champion/*" --references results/paper/references
"""

from __future__ import annotations

import argparse
import contextlib
import glob
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.evaluation.held_out import cached_reference_rows, evaluate_policy, reference_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.evaluation.seeds import validation_seeds


def candidate_survival(run: Path, count: int) -> tuple[int, np.ndarray] | None:
    """(run seed, per-seed share of fully validated candidates that walked it) of a run."""
    config, state = load_run(run)
    if config.protocol != "robust" or state is None:
        return None
    full = [r for r in state["memory"].get("validation", {}).values() if len(r) == count]
    if not full:
        return None
    walked = np.array([[bool(w[1]) for w in r] for r in full], dtype=float)
    return config.seed, walked.mean(axis=0)


def held_out_successes(run: Path) -> tuple[int, dict] | None:
    """(run seed, held-out seed -> walked 120 s) of a finished run's champion."""
    config, _ = load_run(run)
    path = run / "held_out.csv"
    if config.protocol != "robust" or not path.exists():
        return None
    frame = pd.read_csv(path)
    return config.seed, dict(zip(frame["seed"], frame["success"].astype(bool)))


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run-seeds", default="0,1")
    p.add_argument("--validation-seeds", type=int, default=TrainConfig.validation_seeds)
    p.add_argument("--runs", action="append", default=[],
                   help="glob of robust run folders whose candidates' records are read")
    p.add_argument("--references", default="results/paper/references",
                   help="reference cache, for the references' held-out rates")
    p.add_argument("--held-out-seeds", type=int, default=TrainConfig.held_out_seeds)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default=None, help="write the per-seed table here (CSV)")
    p.add_argument("--no-walks", action="store_true",
                   help="walk nothing: only read the runs (candidates and held-out seeds)")
    ns = p.parse_args(argv)
    run_seeds = [int(s) for s in ns.run_seeds.split(",")]
    config = TrainConfig(agent_type="gafrl-c")
    env = config.env_config_dict()
    shares: dict[int, list[np.ndarray]] = {s: [] for s in run_seeds}
    held: dict[int, list[dict]] = {s: [] for s in run_seeds}
    for pattern in ns.runs:
        for run in sorted(glob.glob(pattern)):
            found = candidate_survival(Path(run), ns.validation_seeds)
            if found and found[0] in shares:
                shares[found[0]].append(found[1])
            walked = held_out_successes(Path(run))
            if walked and walked[0] in held:
                held[walked[0]].append(walked[1])
    rows, summary = [], []
    with contextlib.ExitStack() as stack:
        pool = None if ns.no_walks else stack.enter_context(WorkerPool(env, workers=ns.workers))
        for run_seed in run_seeds:
            seeds = validation_seeds(run_seed, ns.validation_seeds)
            missing = [{"walk_time_s": float("nan"), "success": False}] * len(seeds)
            walks = {name: (missing if pool is None else evaluate_policy(
                pool, reference_policy(name, env), run_seed, len(seeds),
                config.max_walk_time_s, seeds=seeds)) for name in ("linear", "expert")}
            share = np.mean(shares[run_seed], axis=0) if shares[run_seed] else None
            for k, seed in enumerate(seeds):
                rows.append({"run_seed": run_seed, "index": k, "seed": seed,
                             "linear_walk_s": walks["linear"][k]["walk_time_s"],
                             "expert_walk_s": walks["expert"][k]["walk_time_s"],
                             "candidates_walked_share":
                                 round(float(share[k]), 2) if share is not None else ""})
            line = {"run_seed": run_seed, "runs_read": len(shares[run_seed])}
            for name in ("linear", "expert"):
                line[f"{name}_validation"] = "not walked" if pool is None else \
                    f"{sum(bool(w['success']) for w in walks[name])}/{len(seeds)}"
                cached = cached_reference_rows(name, env, run_seed, ns.held_out_seeds,
                                               config.max_walk_time_s, Path(ns.references))
                line[f"{name}_held_out"] = (f"{sum(bool(r['success']) for r in cached)}/"
                                            f"{len(cached)}" if cached else "not cached")
            if share is not None:
                line["seeds_walked_by_<20%_of_candidates"] = int((share < 0.2).sum())
            if held[run_seed]:  # held-out seeds by how many of the runs' champions walk them
                seeds_of = held[run_seed][0].keys()
                walkers = [sum(h[k] for h in held[run_seed]) for k in seeds_of]
                line["held_out_seeds_by_champions_walking"] = " ".join(
                    f"{n}:{walkers.count(n)}" for n in range(len(held[run_seed]) + 1))
            summary.append(line)
    table = pd.DataFrame(rows)
    with pd.option_context("display.max_columns", None, "display.width", 200):
        print(table.to_string(index=False))
        print()
        print(pd.DataFrame(summary).to_string(index=False))
    if ns.out:
        Path(ns.out).parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(ns.out, index=False)
    return table


if __name__ == "__main__":
    main()
