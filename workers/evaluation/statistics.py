"""The statistics the results are read with: binomial and bootstrap intervals, paired tests
and rank correlation (pure Python and numpy; they read results and never feed a run's bits)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

WILSON_Z = 1.959963984540054
"""z of a two-sided 95 % interval."""


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if trials <= 0:
        raise ValueError(f"wilson_interval needs trials >= 1, got {trials}")
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def discordant(first: Sequence[bool], second: Sequence[bool]) -> tuple[int, int]:
    """Two controllers' outcomes on the same seeds, in the same order: (seeds only the first
    succeeded on, seeds only the second succeeded on), the counts ``mcnemar_exact`` takes."""
    if len(first) != len(second):
        raise ValueError(f"discordant needs outcomes on the same seeds, got {len(first)} and "
                         f"{len(second)}")
    pairs = [(bool(a), bool(b)) for a, b in zip(first, second)]
    return sum(a and not b for a, b in pairs), sum(b and not a for a, b in pairs)


def mcnemar_exact(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar test of two controllers walked on the same seeds: the
    p-value of the discordant counts (seeds only the first walks, seeds only the second
    walks) under "each discordant seed is a fair coin"."""
    if min(only_first, only_second) < 0:
        raise ValueError(f"discordant counts must be >= 0, got {only_first}, {only_second}")
    n = only_first + only_second
    tail = math.fsum(math.comb(n, k) for k in range(min(only_first, only_second) + 1))
    return min(1.0, 2.0 * tail / 2 ** n)


def bootstrap_mean_interval(values: Sequence[float], rng: np.random.Generator,
                            resamples: int = 4000) -> tuple[float, float, float]:
    """Mean of ``values`` and the 95 % percentile-bootstrap interval of the mean (the
    values resampled with replacement ``resamples`` times from ``rng``)."""
    data = np.asarray(values, dtype=np.float64)
    if data.size == 0 or not np.isfinite(data).all():
        raise ValueError(f"bootstrap_mean_interval needs finite values, got {data.size} "
                         f"values with {int((~np.isfinite(data)).sum())} not finite")
    if resamples < 1:
        raise ValueError(f"resamples must be >= 1, got {resamples}")
    means = data[rng.integers(0, data.size, size=(resamples, data.size))].mean(axis=1)
    return (float(data.mean()), float(np.quantile(means, 0.025)),
            float(np.quantile(means, 0.975)))


def average_ranks(values: Sequence[float]) -> np.ndarray:
    """Ranks 1..n of ``values``, ties sharing their average rank."""
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="stable")
    ranks = np.empty(len(values))
    sorted_values = values[order]
    start = 0
    while start < len(values):
        stop = start
        while stop + 1 < len(values) and sorted_values[stop + 1] == sorted_values[start]:
            stop += 1
        ranks[order[start:stop + 1]] = (start + stop) / 2 + 1
        start = stop + 1
    return ranks


def spearman_rho(first: Sequence[float], second: Sequence[float]) -> float:
    """Spearman's rank correlation (Pearson on average ranks) of two paired samples; NaN
    when fewer than 3 pairs or when either side is constant."""
    if len(first) != len(second):
        raise ValueError(f"spearman_rho needs paired samples, got {len(first)} and {len(second)}")
    a, b = average_ranks(first), average_ranks(second)
    if len(a) < 3 or a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def percentile_censored(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0–100, numpy's linear rule) of values that may hold +inf (a
    figure beyond the measured range, as a J50 that never drops below one half): numpy's own
    value wherever it is defined, else inf when the rank falls on or next to an infinite
    value (numpy gives NaN there, from inf − inf)."""
    if not 0.0 <= q <= 100.0:
        raise ValueError(f"q must be a percentile in [0, 100], got {q!r}")
    data = np.sort(np.asarray(values, dtype=np.float64))
    if data.size == 0 or np.isnan(data).any():
        raise ValueError("percentile_censored needs at least one value and no NaN")
    with np.errstate(invalid="ignore"):  # inf − inf: the NaN handled below
        value = float(np.percentile(data, q))
    if not math.isnan(value):
        return value
    position = q / 100.0 * (data.size - 1)
    lower = int(math.floor(position))
    if position == lower:
        return float(data[lower])
    return math.inf


def iqm(values: Sequence[float]) -> float:
    """The interquartile mean (Agarwal et al., NeurIPS 2021): the mean of the values left
    after cutting ``int(n / 4)`` from each end of the sorted values, as rliable's
    ``aggregate_iqm`` (``scipy.stats.trim_mean(values, 0.25)``) computes it; summed
    exactly (``math.fsum``), so no SIMD path enters."""
    x = np.sort(np.asarray(values, dtype=float).ravel())
    if x.size == 0:
        raise ValueError("iqm needs at least one value")
    cut = int(0.25 * x.size)
    kept = x[cut:x.size - cut]
    return math.fsum(kept.tolist()) / kept.size


def stratified_bootstrap(scores: Sequence[Sequence[float]], statistic,
                         rng: np.random.Generator, reps: int = 2000,
                         level: float = 0.95) -> tuple[float, float, float]:
    """(point estimate, low, high) of ``statistic`` over the runs of several strata (rows of
    ``scores``: one row per stratum, e.g. per learner and curve point, one value per run
    seed), with a percentile interval from resampling the runs of each stratum with
    replacement, every stratum alike (rliable's stratified bootstrap). ``statistic`` takes
    the flattened scores of all strata."""
    rows = [np.asarray(r, dtype=float) for r in scores]
    if not rows or any(r.size == 0 for r in rows):
        raise ValueError("stratified_bootstrap needs at least one run in every stratum")
    point = float(statistic(np.concatenate(rows)))
    draws = np.empty(reps)
    for k in range(reps):
        draws[k] = statistic(np.concatenate([r[rng.integers(0, r.size, r.size)]
                                             for r in rows]))
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(draws, [tail, 1.0 - tail])
    return point, float(low), float(high)
