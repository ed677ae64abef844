"""The balance-quality targets a robust run is held to, checked from what the run folder logs.

A run's champion is compared with the linear law (3, 1) on the run's own held-out seeds: walks
not worse by the exact McNemar test, chatter at or under a ceiling in each plane, RMS ZMP
tracking error at or under the law's in each plane (both pooled over every step, as in
``held_out_summary.csv``), and, where push grids were run (``benchmarks/push_recovery.py``),
J50 within a tolerance of the law's in every direction. Over a set of runs, the pooled walks
must reach the law's pooled walks minus a slack. Nothing is walked here: every figure is read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped_marl.workers.training.run_folder import load_run, recorded_path
from biped_marl.workers.evaluation.seeds import held_out_seeds
from biped_marl.workers.evaluation.statistics import discordant, mcnemar_exact

PUSH_DIRECTIONS = ("forward", "backward", "left", "right")
"""The push directions of ``benchmarks/push_recovery.py``'s J50 table, in its order."""
PAIRED_RESAMPLES = 2000
"""Bootstrap resamples of the scenarios for a paired J50 difference."""
PAIRED_SEED = 20261218
"""Seed of the paired bootstrap's generator (an instrument's own stream)."""


@dataclass(frozen=True)
class Targets:
    """The thresholds of the balance-quality targets."""

    mcnemar_alpha: float = 0.05
    """Walks are 'not worse' than the law's when the McNemar p-value is at least this."""
    chatter_ceiling: float = 0.25
    """Largest share of control steps whose measured ZMP jumps > 4 cm, per plane."""
    j50_tolerance_ns: float = 0.25
    """How far below the law's J50 a champion's may lie in any direction (N·s)."""
    pooled_walks_slack: int = 3
    """How many fewer walks than the law's, pooled over the runs, are allowed."""


def law_rows(run: Path, name: str = "linear"):
    """A reference's walks on the run's held-out seeds, read from the run's reference cache
    (the newest ``reference_<name>_*.csv`` with exactly those seeds), as a DataFrame indexed
    by seed; None when the cache holds none. Files cached under other code count: the walks'
    seeds are what is matched, not the source fingerprint."""
    import pandas as pd

    config, _ = load_run(run)
    cache = recorded_path(run, config.reference_cache) if config.reference_cache else run
    seeds = held_out_seeds(config.seed, config.held_out_seeds)
    found = [p for p in sorted(cache.glob(f"reference_{name}_*.csv"),
                               key=lambda p: p.stat().st_mtime)
             if [int(s) for s in pd.read_csv(p)["seed"]] == seeds]
    return pd.read_csv(found[-1]).set_index("seed") if found else None


def read_j50(folder: Path) -> dict[str, float] | None:
    """J50 per direction (N·s) from a push grid's ``push_recovery_j50.csv``; None when the
    grid was not run."""
    import pandas as pd

    path = Path(folder) / "push_recovery_j50.csv"
    if not path.exists():
        return None
    table = pd.read_csv(path).set_index("direction")["j50_ns"]
    missing = [d for d in PUSH_DIRECTIONS if d not in table.index]
    if missing:
        raise ValueError(f"{path}: expected J50 rows for {list(PUSH_DIRECTIONS)}, "
                         f"missing {missing}")
    return {d: float(table[d]) for d in PUSH_DIRECTIONS}


def paired_j50_draws(first: Path, second: Path, resamples: int = PAIRED_RESAMPLES
                     ) -> dict[str, tuple[float, np.ndarray]] | None:
    """J50 of the push grid in folder ``first`` minus that in ``second`` per direction (N·s)
    and its paired bootstrap draws: the same resampled (seed, phase) scenarios for both, so
    what the two grids share (the scenario's other disturbances) cancels, and the same draws
    for every pair of grids with as many scenarios. The grids must have walked the same
    scenarios and impulses. None when either grid's walks (``push_recovery.csv``) are
    missing; a draw is ±inf or NaN where a resample's J50 leaves the impulse grid."""
    import pandas as pd

    from biped_marl.workers.evaluation.pushes import j50, scenario_survival

    paths = [Path(f) / "push_recovery.csv" for f in (first, second)]
    if not all(p.exists() for p in paths):
        return None
    frames = [pd.read_csv(p) for p in paths]
    rng = np.random.default_rng([PAIRED_SEED])
    out, draws = {}, None
    for d in PUSH_DIRECTIONS:
        (grid_a, scen_a, surv_a), (grid_b, scen_b, surv_b) = \
            (scenario_survival(f, d) for f in frames)
        if scen_a != scen_b or not np.array_equal(grid_a, grid_b):
            raise ValueError(f"{paths[0]} and {paths[1]} walked different scenarios or "
                             f"impulses ({d}); a paired difference needs the same grid")
        if draws is None:
            draws = rng.integers(0, len(scen_a), (resamples, len(scen_a)))
        boot = np.array([j50(grid_a, surv_a[k].mean(axis=0)) - j50(grid_b, surv_b[k].mean(axis=0))
                         for k in draws])
        diff = j50(grid_a, surv_a.mean(axis=0)) - j50(grid_b, surv_b.mean(axis=0))
        out[d] = (float(diff), boot)
    return out


def paired_j50_difference(first: Path, second: Path, resamples: int = PAIRED_RESAMPLES
                          ) -> dict[str, tuple[float, float, float]] | None:
    """``paired_j50_draws`` as (difference, low, high) per direction: a 95 % interval whose
    bound is ±inf where the resamples' J50 leave the impulse grid in its tail
    (``censored_interval``)."""
    draws = paired_j50_draws(first, second, resamples)
    if draws is None:
        return None
    return {d: (diff, *censored_interval(boot)) for d, (diff, boot) in draws.items()}


def censored_interval(values: np.ndarray) -> tuple[float, float]:
    """The 2.5th and 97.5th percentiles of bootstrap differences that may leave the grid: +inf
    (the first J50 off the grid), −inf (the second off it) or NaN (both; unbounded either
    way). Each bound is ±inf only when its tail reaches such values."""
    from biped_marl.workers.evaluation.statistics import percentile_censored

    values = np.asarray(values, dtype=float)
    floor = np.finfo(float).min  # below every difference: an order statistic, not a value
    upper = np.where(np.isnan(values), np.inf, np.where(values == -np.inf, floor, values))
    lower = np.where(np.isnan(values), np.inf, np.where(values == np.inf, floor, -values))
    return -percentile_censored(lower, 97.5) + 0.0, percentile_censored(upper, 97.5) + 0.0


def score_run(run: Path, push: dict[str, float] | None, law_push: dict[str, float] | None,
              targets: Targets = Targets()) -> dict:
    """One run's figures and verdicts against the law on its seeds. ``push`` and
    ``law_push`` are J50 per direction (None: the push target is not judged)."""
    import pandas as pd

    run = Path(run)
    summary = pd.read_csv(run / "held_out_summary.csv").set_index("controller")
    champ, law = summary.loc["champion"], summary.loc["linear"]
    walks = pd.read_csv(run / "held_out.csv").set_index("seed")
    law_walks = law_rows(run)
    if law_walks is None or not law_walks.index.equals(walks.index):
        raise ValueError(f"{run}: its reference cache holds no linear-law walks on its "
                         f"held-out seeds")
    only_champ, only_law = discordant(walks["success"].tolist(), law_walks["success"].tolist())
    p = mcnemar_exact(only_law, only_champ)
    worse = only_law > only_champ and p < targets.mcnemar_alpha
    row = {"run": run.name, "walks": int(champ["successes"]), "law_walks": int(law["successes"]),
           "only_champion": only_champ, "only_law": only_law, "mcnemar_p": p,
           "walks_ok": not worse}
    for plane in ("x", "y"):
        row[f"chatter_{plane}"] = float(champ[f"chatter_{plane}_share"])
        row[f"rms_{plane}_m"] = float(champ[f"zmp_rms_{plane}_m"])
        row[f"law_rms_{plane}_m"] = float(law[f"zmp_rms_{plane}_m"])
    row["chatter_ok"] = all(row[f"chatter_{p_}"] <= targets.chatter_ceiling for p_ in "xy")
    row["rms_ok"] = all(row[f"rms_{p_}_m"] <= row[f"law_rms_{p_}_m"] for p_ in "xy")
    judged = push is not None and law_push is not None
    for d in PUSH_DIRECTIONS:
        row[f"j50_{d}_ns"] = push[d] if push else float("nan")
        row[f"law_j50_{d}_ns"] = law_push[d] if law_push else float("nan")
    row["j50_ok"] = (all(push[d] >= law_push[d] - targets.j50_tolerance_ns
                         for d in PUSH_DIRECTIONS) if judged else None)
    verdicts = [row["walks_ok"], row["chatter_ok"], row["rms_ok"], row["j50_ok"]]
    row["all_ok"] = None if None in verdicts else all(verdicts)
    return row


def pooled_walks(rows: list[dict], targets: Targets = Targets()) -> dict:
    """The pooled walks target over a set of scored runs."""
    walks = sum(r["walks"] for r in rows)
    law = sum(r["law_walks"] for r in rows)
    return {"walks": walks, "law_walks": law,
            "pooled_ok": walks >= law - targets.pooled_walks_slack}


def score_runs(runs: list[Path], push_root: Path, law_push: Path,
               targets: Targets = Targets()) -> tuple[list[dict], dict]:
    """Score each run (its push grid is ``push_root/<run name>``) and the pooled walks; each
    row also holds ``j50_minus_law``, the paired J50 difference from the law's grid
    (``paired_j50_difference``; None without both grids' walks)."""
    law_j50 = read_j50(law_push)
    rows = []
    for run in runs:
        grid = Path(push_root) / Path(run).name
        row = score_run(run, read_j50(grid), law_j50, targets)
        row["j50_minus_law"] = paired_j50_difference(grid, law_push)
        rows.append(row)
    return rows, pooled_walks(rows, targets)
