"""Evaluative feedback: each agent's external reinforcement in its own plane.

- **crisp** (Eq. 12): ``r = 0`` if the ZMP lies in S and ``|Δżmp| <= v_u``, else ``-1``. The ZMP
  tested is the filtered *model* ZMP against S shrunk by ``zmp.SUPPORT_MARGIN_M`` (see
  ``zmp.py`` for why), and ``v_u`` is the plane's rate scale.
- **fuzzy** (Table 4, §3.4): ``|Δzmp|`` and ``|Δżmp|``, normalised by the plane's scales and
  clipped to [0, 1], are Zero / Small / Big (triangular MFs at 0, 0.5, 1); the 9 rules give
  Very Bad … Very Good, defuzzified to −1, −0.5, 0, 0.5, 1 (Eq. 9's order) by the product
  t-norm and a weighted average. The result lies in [−1, 1].
"""

from __future__ import annotations

from .fuzzy_sets import table_inference_scalar
from .reward_tables import EVAL_INPUT_CENTRES, EVAL_OUTPUT_VALUES, TABLE4_RULES

from .zmp import inside_support

FEEDBACKS = ("crisp", "fuzzy")
"""The evaluative feedbacks an env can give (``EnvConfig.feedback``)."""
_CENTRES = tuple(float(c) for c in EVAL_INPUT_CENTRES)
_RULE_VALUES = tuple(tuple(float(EVAL_OUTPUT_VALUES[k]) for k in row) for row in TABLE4_RULES)


def crisp_feedback(zmp_model_m: float, support_low_m: float, support_high_m: float,
                   zmp_error_rate_m_s: float, rate_limit_m_s: float) -> float:
    """Eq. 12 in one plane: 0.0 or −1.0."""
    inside = inside_support(zmp_model_m, support_low_m, support_high_m)
    return 0.0 if inside and abs(zmp_error_rate_m_s) <= rate_limit_m_s else -1.0


def fuzzy_feedback(zmp_error_norm: float, zmp_error_rate_norm: float) -> float:
    """Table 4 in one plane, from the normalised error and rate; a value in [−1, 1]."""
    e = min(abs(zmp_error_norm), 1.0)
    de = min(abs(zmp_error_rate_norm), 1.0)
    return table_inference_scalar(e, de, _CENTRES, _CENTRES, _RULE_VALUES)
