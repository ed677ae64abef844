"""The outer capture-point margin of controllers on a run's held-out seeds: does it see the
walks a controller loses at the margin before it loses them?

91 % of the held-out falls follow a side push toward the downhill side of the ground
(``experiments/fall_causes.py``), and the floor champions lose a handful of seeds their start
walks. This walks each controller on the run's held-out seeds and measures, per walk, the
frontal *outer margin* of ``workers.evaluation.quality``: how far the capture point stays inside the
stance foot's outer edge (its smallest value over the walk, and its mean). It prints, per
controller, the walks and the mean of both figures over the seeds every controller walks to
the end (their common survivors), and for each controller after the first the paired
difference against the first on those seeds with a bootstrap 95 % interval; then, for the
seeds only some controllers walk, each controller's smallest margin there. ``--out`` writes
the per-walk table (CSV).

    python experiments/capture_margin.py results/balance/law-odd-confirm-gafrl-b-seed0 \\
        --controllers results/balance/start-law-odd-seed0 \\
        results/balance/law-odd-confirm-gafrl-b-seed0 linear \\
        --out results/balance/margin/law-odd-confirm-gafrl-b-seed0.csv

A controller is anything ``gafrl-eval --policy`` takes (``linear``, ``linear:K1,K2``,
``expert``, a run or replay folder, a policy.json); every one meets the run's task.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.evaluation.controllers import controller_policy
from biped_marl.workers.evaluation.held_out import evaluate_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.evaluation.quality import MARGIN_COLUMNS, QUALITY_COLUMNS
from biped_marl.workers.training.run_folder import RunFolderError, load_run
from biped_marl.workers.evaluation.statistics import bootstrap_mean_interval

BOOTSTRAP = 4000
"""Bootstrap resamples of the seeds."""
SEED = 20261222
"""Seed of the bootstrap's generator (an instrument's own stream)."""
CM = 100.0
"""Centimetres per metre (the printed unit)."""


def walk_table(run: Path, specs: list[str], seeds: int | None, workers: int) -> pd.DataFrame:
    """One row per (controller, held-out seed): success, walk time (s) and the margin
    figures (m)."""
    config, _ = load_run(run)
    count = config.held_out_seeds if seeds is None else seeds
    if not 1 <= count <= config.held_out_seeds:
        raise SystemExit(f"--seeds must lie in 1..{config.held_out_seeds} (the run's "
                         f"held-out seeds), got {count}")
    env = config.env_config_dict()
    try:
        policies = [controller_policy(spec, env) for spec in specs]
    except ValueError as error:
        raise SystemExit(str(error)) from None
    labels = [label for label, _ in policies]
    if len(set(labels)) < len(labels):
        raise SystemExit(f"the controllers' labels must differ, got {labels}")
    frames = []
    with WorkerPool(env, workers=workers) as pool:
        for label, policy in policies:
            rows = evaluate_policy(pool, policy, config.seed, count, config.max_walk_time_s,
                                   figures=QUALITY_COLUMNS + MARGIN_COLUMNS)
            frame = pd.DataFrame(rows).drop(columns=["trace"])
            frame.insert(0, "controller", label)
            frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per controller: walks, and on the common survivors the mean smallest and mean outer
    margin (cm) with the paired difference against the first controller and its interval."""
    success = table.pivot(index="seed", columns="controller", values="success").astype(bool)
    order = list(dict.fromkeys(table["controller"]))
    common = success.index[success[order].all(axis=1)]
    rows, rng = [], np.random.default_rng(SEED)
    figures = {c: table.pivot(index="seed", columns="controller", values=c).loc[common]
               for c in MARGIN_COLUMNS}
    for label in order:
        row = {"controller": label, "walks": int(success[label].sum()),
               "common_survivors": len(common)}
        for column, values in figures.items():
            name = column.replace("outer_margin_y_", "").replace("_m", "")
            row[f"{name}_cm"] = CM * float(values[label].mean())
            if label != order[0]:
                diff = CM * (values[label] - values[order[0]]).to_numpy()
                mean, low, high = bootstrap_mean_interval(diff, rng, BOOTSTRAP)
                row[f"{name}_vs_first_cm"] = f"{mean:+.2f} [{low:+.2f}, {high:+.2f}]"
        rows.append(row)
    return pd.DataFrame(rows)


def marginal_seeds(table: pd.DataFrame) -> pd.DataFrame:
    """The seeds some controllers walk and others do not: each controller's smallest outer
    margin there (cm; negative where it fell)."""
    success = table.pivot(index="seed", columns="controller", values="success").astype(bool)
    mixed = success.index[success.any(axis=1) & ~success.all(axis=1)]
    margin = CM * table.pivot(index="seed", columns="controller",
                              values="outer_margin_y_min_m").loc[mixed]
    order = list(dict.fromkeys(table["controller"]))
    out = margin[order].round(2)
    out.columns = [f"{c} min cm" for c in order]
    out["walked by"] = [", ".join(c for c in order if success.at[s, c]) for s in mixed]
    return out


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="the run whose held-out seeds and task are walked")
    p.add_argument("--controllers", nargs="+", required=True,
                   help="controllers (the first is the one the others are compared with)")
    p.add_argument("--seeds", type=int, default=None, help="held-out seeds walked (a prefix)")
    p.add_argument("--workers", type=int, default=2, help="local Ray workers")
    p.add_argument("--out", type=Path, default=None, help="CSV of the per-walk figures")
    ns = p.parse_args(argv)
    if ns.out is not None and ns.out.exists():
        raise SystemExit(f"--out {ns.out} exists; give a new file")
    try:
        table = walk_table(ns.run, ns.controllers, ns.seeds, ns.workers)
    except RunFolderError as error:
        raise SystemExit(str(error)) from None
    if ns.out is not None:
        ns.out.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(ns.out, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(summary(table).to_string(index=False, float_format=lambda v: f"{v:.2f}"))
        mixed = marginal_seeds(table)
        if len(mixed):
            print(f"\nseeds only some controllers walk ({len(mixed)}):")
            print(mixed.to_string())
    return table


if __name__ == "__main__":
    main()
