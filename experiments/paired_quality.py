"""Balance quality of trained champions against each other and the linear law, seed by seed.

For each run folder given, reads the champion's held-out walks (``held_out.csv``) and the linear
law's walks on the same seeds (from the run's reference cache: the ``reference_linear_*.csv``
whose seeds are the run's; the newest if several). Prints, per controller, the walks and each
quality figure's mean with a bootstrap 95 % interval over the seeds, and for every pair of
controllers the paired difference (first minus second) with its interval and the exact
McNemar p-value of the walks. Intervals that exclude 0 are marked ``*``.

    python experiments/paired_quality.py results/balance/smooth-gafrl-c-seed0 \\
        results/balance/smooth-ga-linear-seed0
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.reporting.balance_targets import law_rows
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.evaluation.statistics import bootstrap_mean_interval, discordant, mcnemar_exact

FIGURES = ("chatter_x_share", "chatter_y_share", "zmp_rms_x_m", "zmp_rms_y_m",
           "smoothness_x_hz", "smoothness_y_hz")
"""The per-walk quality figures compared (``workers.evaluation.quality``)."""
BOOTSTRAP = 4000
"""Bootstrap resamples of the seeds."""
SEED = 20261217
"""Seed of the bootstrap's generator (an instrument's own stream)."""


def interval(values: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
    """Mean and bootstrap 95 % interval of the mean (BOOTSTRAP resamples)."""
    return bootstrap_mean_interval(values, rng, BOOTSTRAP)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--digits", type=int, default=3, help="decimals printed")
    ns = p.parse_args(argv)
    controllers, law = {}, None
    names = [run.name for run in ns.runs]
    if len(set(names)) < len(names):
        raise SystemExit(f"the run folders' names label the controllers and must differ, "
                         f"got {names}")
    for run in ns.runs:
        load_run(run)  # a clear error for a folder that is not a run
        controllers[run.name] = pd.read_csv(run / "held_out.csv").set_index("seed")
        if law is None:
            law = law_rows(run)
    if law is None:
        raise SystemExit("no run's reference cache holds the linear law's walks on its seeds")
    controllers["linear law (3, 1)"] = law
    if any(not w.index.equals(law.index) for w in controllers.values()):
        raise SystemExit("the runs have different held-out seeds")
    rng, d = np.random.default_rng(SEED), ns.digits
    rows = []
    for name, walks in controllers.items():
        row = {"controller": name, "walks": f"{int(walks['success'].sum())}/{len(walks)}"}
        for f in FIGURES:
            mean, low, high = interval(walks[f].to_numpy(float), rng)
            row[f] = f"{mean:.{d}f} [{low:.{d}f}, {high:.{d}f}]"
        rows.append(row)
    for (a, wa), (b, wb) in itertools.combinations(controllers.items(), 2):
        only_a, only_b = discordant(wa["success"].tolist(), wb["success"].tolist())
        row = {"controller": f"{a} − {b}",
               "walks": f"{only_a}/{only_b} p={mcnemar_exact(only_b, only_a):.2f}"}
        for f in FIGURES:
            mean, low, high = interval((wa[f] - wb[f]).to_numpy(float), rng)
            mark = "*" if low > 0 or high < 0 else ""
            row[f] = f"{mean:+.{d}f} [{low:+.{d}f}, {high:+.{d}f}]{mark}"
        rows.append(row)
    frame = pd.DataFrame(rows)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 20)
    print(frame.to_string(index=False))
    return frame


if __name__ == "__main__":
    main()
