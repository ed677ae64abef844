"""What the pooled targets read of one run folder (``workers.reporting.pooled_targets``): the
law's held-out walks on the run's own seeds, the J50 table of its single-push grid
(``benchmarks/push_recovery.py``) and the paired J50 difference of two grids, with a
bootstrap over the scenarios both walked. Nothing is walked here: every figure is read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from biped_marl.workers.training.run_folder import load_run, recorded_path
from biped_marl.workers.evaluation.seeds import held_out_seeds

PUSH_DIRECTIONS = ("forward", "backward", "left", "right")
"""The push directions of ``benchmarks/push_recovery.py``'s J50 table, in its order."""
PAIRED_RESAMPLES = 2000
"""Bootstrap resamples of the scenarios for a paired J50 difference."""
PAIRED_SEED = 20261218
"""Seed of the paired bootstrap's generator (an instrument's own stream)."""


def law_rows(run: Path, name: str = "linear"):
    """A reference's walks on the run's held-out seeds, read from the run's reference cache
    (``cached_walks``: a ``reference_<name>_*.csv`` with exactly those seeds), as a
    DataFrame indexed by seed; None when the cache holds none. Files cached under other code count: the walks'
    seeds are what is matched, not the source fingerprint."""
    config, _ = load_run(run)
    cache = recorded_path(run, config.reference_cache) if config.reference_cache else run
    return cached_walks(cache, name, config.seed, config.held_out_seeds)


def cached_walks(cache: Path, name: str, run_seed: int, count: int):
    """A reference's walks of run seed ``run_seed``'s first ``count`` held-out seeds from the
    reference cache folder ``cache``, as a DataFrame indexed by seed; None when it holds
    none. Of the files with exactly those seeds (walked under different code keys, the
    same walks) the one with the most columns wins, then the last by name: the choice
    depends on the files alone, not on when a checkout wrote them."""
    import pandas as pd

    seeds = held_out_seeds(run_seed, count)
    found = []
    for path in sorted(Path(cache).glob(f"reference_{name}_*.csv")):
        frame = pd.read_csv(path)
        if [int(s) for s in frame["seed"]] == seeds:
            found.append((len(frame.columns), path.name, frame))
    return max(found, key=lambda f: f[:2])[2].set_index("seed") if found else None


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
