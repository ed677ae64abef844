"""Triangular membership functions on ordered centres (paper Fig. 5), and the one bilinear
rule-table inference that the env's fuzzy reward, the fuzzy actor and the fuzzy critic share.
Pure numpy; the learners import it from here.

Each MF's feet sit at the neighbouring centres and the outermost MFs are shoulders (1 beyond
their centre), so the memberships of any input form a partition of unity. ``memberships``
is vectorised; ``partition_scalar`` is the same maths for one float, for per-step use.
"""

from __future__ import annotations

import numpy as np


def memberships(x, centres: np.ndarray) -> np.ndarray:
    """Membership degrees (..., K) of inputs ``x`` (...) in the K triangular MFs at ``centres``.

    ``centres`` must be sorted ascending; it may carry leading batch dimensions (..., K).
    """
    c = np.asarray(centres, dtype=float)
    x = np.asarray(x, dtype=float)[..., None]
    left = c[..., :-1]
    right = c[..., 1:]
    width = np.maximum(right - left, 1e-12)
    # rising edge of MF k+1 and falling edge of MF k on each interval [c_k, c_k+1]
    rise = np.clip((x - left) / width, 0.0, 1.0)
    mu = np.zeros(np.broadcast_shapes(x.shape[:-1] + (c.shape[-1],), c.shape))
    mu[..., 0] = 1.0 - rise[..., 0]
    mu[..., 1:] = rise
    mu[..., 1:-1] -= rise[..., 1:]
    return mu


def partition_scalar(x: float, centres) -> tuple[int, float]:
    """For one float: ``(k, w)`` such that MF k has degree 1 − w and MF k+1 has degree w."""
    n = len(centres)
    if x <= centres[0]:
        return 0, 0.0
    if x >= centres[n - 1]:
        return n - 2, 1.0
    k = 0
    while x > centres[k + 1]:
        k += 1
    width = centres[k + 1] - centres[k]
    return k, (x - centres[k]) / width if width > 0 else 1.0


def table_inference_scalar(x1: float, x2: float, centres1, centres2, rule_values) -> float:
    """Product t-norm, weighted-average output of a 2-input rule table for one sample.

    ``rule_values[i][j]`` is the consequent value of the rule (MF i of x1, MF j of x2).
    """
    i, wi = partition_scalar(x1, centres1)
    j, wj = partition_scalar(x2, centres2)
    return ((1 - wi) * ((1 - wj) * rule_values[i][j] + wj * rule_values[i][j + 1])
            + wi * ((1 - wj) * rule_values[i + 1][j] + wj * rule_values[i + 1][j + 1]))
