"""A linear balance law θ = −(k1·Δzmp + k2·Δżmp), clipped to ±10°: a reference, not a learner.

``benchmarks/calibration.py`` picked (k1, k2) = (3, 1) degrees per normalised unit by a grid
search on training seeds (on the first build; now (3, 1) ties on training successes with
(4.5, 1), docs/calibration.md). It is the learning issue's reference: held-out
evaluations walk it beside the learned champions.
"""

from __future__ import annotations

import numpy as np

from .paper import SWING_LIMIT_DEG
from .policy import GenomePolicy

GENOME_SIZE = 2
"""Two genes: the gains k1 and k2 (degrees per normalised unit)."""
REFERENCE_GAINS = (3.0, 1.0)
"""The reference law's gains, degrees per normalised unit (docs/calibration.md)."""


class LinearLaw(GenomePolicy):
    """θ = clip(−k1·x1 − k2·x2, ±10°) for normalised observations (x1, x2)."""

    kind = "linear"
    GENE_SCALE = np.ones(GENOME_SIZE)

    def __init__(self, k1: float, k2: float) -> None:
        if not (np.isfinite(k1) and np.isfinite(k2)):
            raise ValueError(f"LinearLaw gains must be finite, got ({k1!r}, {k2!r})")
        self.k1, self.k2 = float(k1), float(k2)

    @classmethod
    def from_genome(cls, genome) -> "LinearLaw":
        """Decode (k1, k2)."""
        g = np.asarray(genome, dtype=float)
        if g.shape != (GENOME_SIZE,):
            raise ValueError(f"linear law genome must have shape ({GENOME_SIZE},), got {g.shape}")
        return cls(g[0], g[1])

    def genome(self) -> np.ndarray:
        """(k1, k2)."""
        return np.array([self.k1, self.k2])

    def act(self, x1: float, x2: float) -> float:
        """θ in degrees for one observation."""
        theta = -self.k1 * x1 - self.k2 * x2
        return max(-SWING_LIMIT_DEG, min(SWING_LIMIT_DEG, theta))

    def __call__(self, obs) -> np.ndarray:
        """θ in degrees, shape (..., 1), for observations (..., 2)."""
        x = np.asarray(obs, dtype=float)
        theta = -self.k1 * x[..., 0] - self.k2 * x[..., 1]
        return np.clip(theta, -SWING_LIMIT_DEG, SWING_LIMIT_DEG)[..., None]

    def export(self) -> dict:
        """Named arrays for results."""
        return {"gains_deg_per_unit": self.genome()}


def local_gains(actor, step: float = 1e-3) -> tuple[float, float]:
    """The law's gains at the origin, −∂θ/∂x1 and −∂θ/∂x2 (degrees per normalised unit), by
    central differences: a linear law (k1, k2) gives (k1, k2)."""
    g1 = -(actor.act(step, 0.0) - actor.act(-step, 0.0)) / (2 * step)
    g2 = -(actor.act(0.0, step) - actor.act(0.0, -step)) / (2 * step)
    return g1, g2
