"""Sizing the robust search for a pool of workers: what a larger cluster buys.

A robust generation runs 2·P·K window rollouts of W s (P genomes per agent, K scenarios),
which split across the workers, then the validation race: M walks of up to 120 s of (usually)
one fresh candidate, all queued at once on a large pool (``validation.lookahead``). However
many workers there are, one 120 s walk is the race's floor, and the critics' TD updates run on
the driver. So a larger cluster cannot make the default generation much faster; what it can
buy is more windows per generation at the same wall time:

- **more scenarios K**: each genome is judged on more seeds, a less noisy fitness (the
  noisy-fitness literature's resampling); and
- **a larger population P**: more of the search space per generation.

``sized_for(workers)`` gives P and K for a pool: the robust defaults up to
``BASE_WORKERS`` workers; beyond, K doubles and P grows so that every worker has at least
``WINDOWS_PER_WORKER`` windows per generation. ``gafrl-train --size-for-workers N`` writes
them into the config, which records them, so a run's results depend on its config alone,
never on the pool that runs it (`benchmarks/pool_scaling_model.py` predicts the speedup).
"""

from __future__ import annotations

import math

BASE_WORKERS = 8
"""Up to this many workers the robust defaults (P 20, K 6) are kept."""
WINDOWS_PER_WORKER = 36
"""Beyond BASE_WORKERS: window rollouts per worker and generation that the sizing keeps."""
BASE_POPULATION = 20
"""The robust protocol's population (``defaults.PROTOCOL_DEFAULTS``)."""
BASE_SCENARIOS = 6
"""The robust protocol's scenarios K (``TrainConfig.scenarios``)."""


def sized_for(workers: int) -> tuple[int, int]:
    """(population P, scenarios K) of the robust search sized for ``workers`` workers."""
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"--size-for-workers must be an integer >= 1, got {workers!r}")
    if workers <= BASE_WORKERS:
        return BASE_POPULATION, BASE_SCENARIOS
    scenarios = 2 * BASE_SCENARIOS
    population = max(BASE_POPULATION,
                     2 * math.ceil(WINDOWS_PER_WORKER * workers / (2 * scenarios) / 2))
    return population, scenarios
