"""The gradient-based FRL baseline (paper Fig. 12; GARIC-style: Berenji & Khedkar 1992,
IEEE TNN 3(5)).

At every control step the SAM perturbs the recommended action, the critic learns by TD, and
the actor's parameters move by ``Δp = η · scale_p² · s(t) · r̂ · sgn(Δv/ΔF) · ∂F/∂p``: the MF
centres of the fuzzy ASN, or the weights of the NN actor (``frl-nn``). ``scale_p`` is the
parameter's gene scale (1 for an output centre in degrees, 0.1 for an input centre or a
weight, as for GA mutation), so that every parameter moves by the same share of its range;
with one η for all, the input centres (range 2) ran away within a few trials while the
output centres (range 20) barely moved. ``sgn(Δv/ΔF)`` is estimated from the last two
steps' changes in value and applied action.
"""

from __future__ import annotations

import math

import numpy as np


from .sam import StochasticActionModifier

LEARNING_RATE = 0.01
"""η of the actor update (the paper gives none; GARIC's order of magnitude)."""


class FRLLearner:
    """One agent's online actor-critic learner."""

    def __init__(self, actor, critic, sam: StochasticActionModifier,
                 learning_rate: float = LEARNING_RATE) -> None:
        if not (math.isfinite(learning_rate) and learning_rate >= 0):
            raise ValueError(f"FRL learning_rate must be >= 0, got {learning_rate!r}")
        self.actor, self.critic, self.sam = actor, critic, sam
        self.learning_rate = float(learning_rate)
        self._rates = self.learning_rate * np.asarray(actor.gene_scale(), dtype=float) ** 2
        self.new_episode()

    def new_episode(self) -> None:
        """Forget the last transition: the next state is a start state."""
        self._x = None
        self._applied = None
        self._perturbation = 0.0
        self._last_r_hat = 0.0
        self._prev_value = None
        self._prev_applied = None

    def act(self, x) -> float:
        """The applied action F' (degrees) at observation ``x``; remembers it for ``learn``."""
        x1, x2 = float(x[0]), float(x[1])
        recommended = self.actor.act(x1, x2)
        applied, perturbation = self.sam.modify(recommended, self._last_r_hat)
        self._x = (x1, x2)
        self._applied = applied
        self._perturbation = perturbation
        return applied

    def learn(self, r: float, x_next, failed: bool) -> float:
        """Critic TD update and actor gradient step for the last action; return r̂."""
        if self._x is None:
            raise RuntimeError("FRLLearner.learn() needs an act() first")
        x = self._x
        value = self.critic.value(x)
        r_hat = self.critic.update(x, r, x_next, start=False, failed=failed)
        sign = 0.0
        if self._prev_value is not None and self._applied != self._prev_applied:
            slope = (value - self._prev_value) / (self._applied - self._prev_applied)
            sign = 1.0 if slope > 0 else (-1.0 if slope < 0 else 0.0)
        if sign != 0.0 and self._perturbation != 0.0 and r_hat != 0.0:
            step = self._perturbation * r_hat * sign
            self.actor.apply_update(step * self._rates * self.actor.gradient(*x))
        self._prev_value, self._prev_applied = value, self._applied
        self._last_r_hat = r_hat
        return r_hat
