"""The env's reward definition and action bound, as data (the paper's Table 4, §5.1).

The env owns these: its fuzzy evaluative feedback *is* Table 4, and the body-swing bound is
its action space. The learners' fuzzy critic is initialised from the same table and imports
it from here (``agents/paper.py`` re-exports it, so the paper's numbers read in one place).
Eq. 12's constants live beside the ZMP: ``zmp.SUPPORT_MARGIN_M`` and the plane's rate scale.
"""

from __future__ import annotations

import numpy as np

EVAL_INPUT_LABELS = ("Zero", "Small", "Big")
"""Labels of |Δzmp| and |Δżmp| (Table 4)."""
EVAL_OUTPUT_LABELS = ("Very Bad", "Bad", "OK", "Good", "Very Good")
"""Labels of the fuzzy reinforcement, worst to best, so that Eq. 9's order holds."""
_T4 = [["Very Good", "Good", "OK"],
       ["Good", "OK", "Bad"],
       ["Bad", "Very Bad", "Very Bad"]]
TABLE4_RULES = np.array([[EVAL_OUTPUT_LABELS.index(v) for v in row] for row in _T4],
                        dtype=np.int64)
"""Table 4: output label index for (|Δzmp| label row, |Δżmp| label column)."""
EVAL_INPUT_CENTRES = np.array([0.0, 0.5, 1.0])
"""MF centres of the normalised |Δzmp| and |Δżmp| for Zero, Small, Big (Table 4)."""
EVAL_OUTPUT_VALUES = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
"""Defuzzified value of each output label: −1 ≤ … ≤ 1, in Eq. 9's order (Table 4)."""
SWING_LIMIT_DEG = 10.0
"""Largest body-swing magnitude (degrees): the outermost output MF centre (§5.1)."""
for _arr in (TABLE4_RULES, EVAL_INPUT_CENTRES, EVAL_OUTPUT_VALUES):
    _arr.setflags(write=False)
