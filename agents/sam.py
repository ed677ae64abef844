"""The stochastic action modifier (SAM) of GARIC (Berenji & Khedkar 1992, IEEE TNN 3(5)).

``F' ~ N(F, σ)`` with ``σ = sigma0_deg · exp(−r̂)``, where r̂ is the last internal
reinforcement: the better the recent reinforcement, the less exploration. F' is clipped to
the ±10° action box. The perturbation ``s = (F' − F) / σ`` is what the FRL actor update uses.
During GA evaluation the SAM is off by default (a deterministic policy).
"""

from __future__ import annotations

import math

import numpy as np

from .paper import SWING_LIMIT_DEG

MAX_SIGMA_DEG = SWING_LIMIT_DEG
"""σ never exceeds the action box's half-width (degrees)."""


class StochasticActionModifier:
    """Gaussian exploration around the recommended action, seeded by a Generator."""

    def __init__(self, rng: np.random.Generator, sigma0_deg: float = 1.0,
                 enabled: bool = True) -> None:
        if not (math.isfinite(sigma0_deg) and sigma0_deg > 0):
            raise ValueError(f"SAM sigma0_deg must be > 0, got {sigma0_deg!r}")
        self.rng = rng
        self.sigma0_deg = float(sigma0_deg)
        self.enabled = enabled

    def sigma(self, r_hat: float) -> float:
        """σ in degrees for the last internal reinforcement r̂."""
        return min(MAX_SIGMA_DEG, self.sigma0_deg * math.exp(-float(r_hat)))

    def modify(self, action_deg: float, r_hat: float) -> tuple[float, float]:
        """Return ``(F', s)``: the applied action (degrees) and the normalised perturbation."""
        if not self.enabled:
            return action_deg, 0.0
        sigma = self.sigma(r_hat)
        applied = float(self.rng.normal(action_deg, sigma))
        applied = max(-SWING_LIMIT_DEG, min(SWING_LIMIT_DEG, applied))
        return applied, (applied - action_deg) / sigma
