"""The outer capture-point margin on a run's training windows: where a margin grade can
tell genomes apart.

The held-out walks last 120 s; the GA's windows last ``window_s`` (8 s) with the window
pushes of the run's config. This walks each controller on the scenario seeds of the run's
first ``--generations`` generations, exactly as the robust protocol walks a genome (the
window's duration, disturbances and seeds), and prints per controller the windows it falls
in and percentiles of the survived windows' smallest frontal outer margin
(``workers.evaluation.quality.outer_margin_m``, cm). ``quality.MARGIN_CAP_M`` was read from this table.

    python experiments/window_margins.py results/balance/law-odd-margin-gafrl-b-seed1 \\
        --controllers results/balance/start-law-odd-seed1 linear

A controller is anything ``gafrl-eval --policy`` takes (``linear``, ``linear:K1,K2``,
``expert``, a run or replay folder, a policy.json).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.controllers import controller_policy
from biped_marl.workers.evaluation.tasks import make_rollout_task
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import RunFolderError, load_run
from biped_marl.workers.evaluation.seeds import scenario_seeds

PERCENTILES = (0, 5, 10, 25, 50, 75)
"""The percentiles of the survived windows' smallest margin printed."""
CM = 100.0
"""Centimetres per metre (the printed unit)."""


def window_table(run: Path, specs: list[str], generations: int, workers: int) -> pd.DataFrame:
    """Per controller: windows walked and fallen in, and percentiles of the survived
    windows' smallest outer margin (cm)."""
    config, _ = load_run(run)
    if config.protocol != "robust":
        raise SystemExit(f"{run}: the windows are the robust protocol's, got a "
                         f"{config.protocol!r} run")
    env, ranges = config.env_config_dict(), config.window_disturbances_dict()
    seeds = [s for g in range(generations) for s in scenario_seeds(config.seed, g,
                                                                    config.scenarios)]
    rows = []
    with WorkerPool(env, workers=workers) as pool:
        for spec in specs:
            try:
                label, policy = controller_policy(spec, env)
            except ValueError as error:
                raise SystemExit(str(error)) from None
            genomes = {a: np.asarray(policy["agents"][a]["genome"]) for a in AGENTS}
            tasks = [make_rollout_task(policy["actor_kind"], genomes, policy["critics"], s,
                                       config.window_s, k, disturbances=ranges,
                                       keep_transitions=False) for k, s in enumerate(seeds)]
            results = pool.map(tasks)
            margins = [r.quality["outer_margin_y_min_m"] for r in results if not r.fell]
            row = {"controller": label, "windows": len(results),
                   "fell": sum(r.fell for r in results)}
            row.update({f"p{q}_cm": CM * float(np.percentile(margins, q)) for q in PERCENTILES})
            rows.append(row)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="the robust run whose windows are walked")
    p.add_argument("--controllers", nargs="+", required=True, help="controllers walked")
    p.add_argument("--generations", type=int, default=10,
                   help="generations whose scenario seeds are walked (from generation 0)")
    p.add_argument("--workers", type=int, default=2, help="local Ray workers")
    ns = p.parse_args(argv)
    if ns.generations < 1:
        raise SystemExit(f"--generations must be at least 1, got {ns.generations}")
    try:
        table = window_table(ns.run, ns.controllers, ns.generations, ns.workers)
    except RunFolderError as error:
        raise SystemExit(str(error)) from None
    print(table.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    return table


if __name__ == "__main__":
    main()
