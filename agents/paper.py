"""The paper's parameters and rule tables, in one place, as data.

Zhou & Meng, "Robot learning with GA-based fuzzy reinforcement learning agents" (the project's
source paper). Labels are stored as indices; the label names are kept beside them.
"""

from __future__ import annotations

import numpy as np

# --- Table 3: balancing rules (sagittal; the frontal plane uses the same table, §5.2) -------
INPUT_LABELS = ("NM", "NS", "ZE", "PS", "PM")
"""Labels of each ASN input, Δzmp and Δżmp (§5.1)."""
OUTPUT_LABELS = ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")
"""Labels of the ASN output, the body-swing angle θ^d (§5.1)."""
_T3 = [["PB", "PB", "PM", "PS", "ZE"],
       ["PB", "PM", "PS", "ZE", "NS"],
       ["PM", "PS", "ZE", "NS", "NM"],
       ["PS", "ZE", "NS", "NM", "NB"],
       ["ZE", "NS", "NM", "NB", "NB"]]
TABLE3_RULES = np.array([[OUTPUT_LABELS.index(v) for v in row] for row in _T3], dtype=np.int64)
"""Table 3: output label index for (Δzmp label row, Δżmp label column)."""
TABLE3_RULES.setflags(write=False)

INITIAL_INPUT_CENTRES = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
"""Initial MF centres of each normalised input (§5.1: inputs lie in [-1, 1])."""
INITIAL_OUTPUT_CENTRES_DEG = np.array([-10.0, -6.6, -3.3, 0.0, 3.3, 6.6, 10.0])
"""Initial MF centres of θ^d in degrees (§5.1, Fig. 10a)."""
LEARNED_OUTPUT_CENTRES_EXAMPLE_DEG = np.array([-8.90, -4.06, -1.78, 0.0, 3.31, 7.78, 9.91])
"""The paper's example of learned output centres (§5.1, Fig. 10b); for reference only."""
for _arr in (INITIAL_INPUT_CENTRES, INITIAL_OUTPUT_CENTRES_DEG,
             LEARNED_OUTPUT_CENTRES_EXAMPLE_DEG):
    _arr.setflags(write=False)

# --- Table 4: evaluation rules (fuzzy evaluative feedback, §3.4 and §5.2) -------------------
# The env owns its reward definition; re-exported here so that the paper's numbers read in
# one place.
from biped_marl.reward_tables import (EVAL_INPUT_CENTRES, EVAL_INPUT_LABELS,  # noqa: E402,F401
                                      EVAL_OUTPUT_LABELS, EVAL_OUTPUT_VALUES, SWING_LIMIT_DEG,
                                      TABLE4_RULES)

# --- Critic (Eqs. 3–6, §5.1) -----------------------------------------------------------------
GAMMA = 0.9
"""Discount rate γ of Eq. 3 (§5.1)."""
BETA = 0.2
"""Output-layer learning rate β of Eqs. 4–5 (§5.1)."""
BETA_H = 0.2
"""Hidden-layer learning rate β_h of Eq. 6 (§5.1)."""
CRITIC_HIDDEN_UNITS = 5
"""Hidden units of the 3-layer critic (§5.1)."""
CRITIC_INIT_RANGE = (-0.1, 0.1)
"""Uniform range of the critic's initial weights (§5.1)."""

# --- Genetic algorithm (§3.3.2, §5.1) --------------------------------------------------------
POPULATION = 100
"""Population size POP (§5.1)."""
CROSSOVER_PROBABILITY = 0.9
"""Crossover probability, at random sites (§5.1)."""
MUTATION_PROBABILITY = 0.1
"""Mutation probability, at one random site (§5.1)."""
MUTATION_RANGE = 1.0
"""Mutation adds U(−1, 1) (§5.1), in output units (degrees)."""

# --- Table 5: iterations to a 120 s walk -------------------------------------------------------
TABLE5_ITERATIONS = {"garl": 88, "gafrl-a": 59, "gafrl-b": 50, "gafrl-c": 33}
"""Iterations each agent type needed for a 120 s walk in the paper (Table 5, §5.3)."""
SUCCESS_WALK_TIME_S = 120.0
"""A learned strategy succeeds when the champion walks this long (§5.3)."""
