"""Seed derivation on the driver: every random stream of a run comes from its run seed.

Each purpose has its own index, so training resets, scenarios, validation and held-out
seeds never collide, and nothing depends on which worker ran what.
"""

from __future__ import annotations

import numpy as np

(RESET, CHAMPION, GA, CRITIC, HELD_OUT, SAM, ACTOR, SCENARIO, VALIDATION,
 PUSH_VALIDATION, PUSH_GRADE) = range(11)
"""Purposes of derived seeds (their values are part of every result: never renumber)."""
CRITIC_RANKING, WINDOW_DESIGN, QUALITY_KEYS = 1000, 1001, 1002
"""Purposes of the experiment instruments' seeds, apart from every training stream. The
critic sweep shares 1001 with the window design: its published tables were drawn so, and a
new number would change them (``experiments/critic_sweep.py``)."""


def derived_seed(*key: int) -> int:
    """A 32-bit seed from a tuple of non-negative integers (SeedSequence entropy)."""
    return int(np.random.SeedSequence(list(key)).generate_state(1)[0])


def agent_rng(run_seed: int, purpose: int, agent_index: int) -> np.random.Generator:
    """The Generator of one (run seed, purpose, agent) stream."""
    return np.random.default_rng(np.random.SeedSequence([run_seed, purpose, agent_index]))


def held_out_seeds(run_seed: int, count: int) -> list[int]:
    """The run's held-out reset seeds, disjoint in derivation from training resets."""
    return [derived_seed(run_seed, HELD_OUT, k) for k in range(count)]


def validation_seeds(run_seed: int, count: int) -> list[int]:
    """The run's validation seeds: fixed for the run, apart from training and held-out."""
    return [derived_seed(run_seed, VALIDATION, k) for k in range(count)]


def push_validation_seeds(run_seed: int, count: int) -> list[int]:
    """The run's push-validation scenario seeds (``workers.training.push_validation``): fixed for the
    run, apart from every other stream."""
    return [derived_seed(run_seed, PUSH_VALIDATION, k) for k in range(count)]


def push_grade_seeds(run_seed: int, generation: int, count: int) -> list[int]:
    """Generation ``generation``'s push-grade scenario seeds (``workers.training.push_grade``): shared
    by every genome of the generation, apart from every other stream."""
    return [derived_seed(run_seed, PUSH_GRADE, generation, k) for k in range(count)]


def scenario_seeds(run_seed: int, generation: int, count: int, *genome_key: int) -> list[int]:
    """Generation ``generation``'s K scenario seeds: shared by every evaluation (common
    random numbers), or one set per genome when ``genome_key`` (agent, index) is given."""
    return [derived_seed(run_seed, SCENARIO, generation, *genome_key, k) for k in range(count)]
