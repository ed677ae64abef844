"""The 3-layer neural-network actor of GARL (paper Table 1, §3.3.2).

2 inputs plus a bias input, 5 sigmoid hidden units, and an output
``θ = 10° · tanh(w · [y, 1])`` scaled to ±10°. The genome is all 21 weights (15 hidden + 6
output), initialised at random.
"""

from __future__ import annotations

import math

import numpy as np

from .policy import GenomePolicy
from .paper import SWING_LIMIT_DEG

N_HIDDEN = 5
GENOME_SIZE = N_HIDDEN * 3 + N_HIDDEN + 1
"""21 genes: the hidden weights (5 × 3, bias included) then the output weights (5 + bias)."""
INIT_RANGE = 1.0
"""Random genomes are uniform in ±INIT_RANGE."""
GENE_SCALE = np.full(GENOME_SIZE, 0.1)
"""Mutation scale per gene: U(−1, 1)° over the ±10° output, as a fraction of a weight's
initial range (2 of 20: 0.1)."""


def _sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


class NeuralActor(GenomePolicy):
    """A 2-5-1 sigmoid network mapping observations (..., 2) to θ (..., 1) in degrees."""

    kind = "nn"
    GENE_SCALE = GENE_SCALE

    def __init__(self, hidden_weights, output_weights) -> None:
        self.w_hidden = np.array(hidden_weights, dtype=float).reshape(N_HIDDEN, 3)
        self.w_out = np.array(output_weights, dtype=float).reshape(N_HIDDEN + 1)
        if not (np.all(np.isfinite(self.w_hidden)) and np.all(np.isfinite(self.w_out))):
            raise ValueError("NeuralActor weights must be finite")
        self._rows = self.w_hidden.tolist()
        self._out = self.w_out.tolist()

    @classmethod
    def random(cls, rng: np.random.Generator) -> "NeuralActor":
        """Weights uniform in ±INIT_RANGE, drawn from ``rng``."""
        return cls.from_genome(rng.uniform(-INIT_RANGE, INIT_RANGE, GENOME_SIZE))

    @classmethod
    def from_genome(cls, genome) -> "NeuralActor":
        """Decode a 21-gene genome."""
        g = np.asarray(genome, dtype=float)
        if g.shape != (GENOME_SIZE,):
            raise ValueError(f"NN actor genome must have shape ({GENOME_SIZE},), got {g.shape}")
        return cls(g[:3 * N_HIDDEN], g[3 * N_HIDDEN:])

    def genome(self) -> np.ndarray:
        """All 21 weights."""
        return np.concatenate([self.w_hidden.reshape(-1), self.w_out])

    def __call__(self, obs) -> np.ndarray:
        """θ in degrees, shape (..., 1), for observations (..., 2). Vectorised."""
        x = np.asarray(obs, dtype=float)
        if x.shape[-1] != 2:
            raise ValueError(f"NN actor observations must end in 2 values, got shape {x.shape}")
        xb = np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)
        y = _sigmoid(xb @ self.w_hidden.T)
        z = y @ self.w_out[:N_HIDDEN] + self.w_out[N_HIDDEN]
        return (SWING_LIMIT_DEG * np.tanh(z))[..., None]

    def _hidden(self, x1: float, x2: float) -> list[float]:
        return [1.0 / (1.0 + math.exp(-(w1 * x1 + w2 * x2 + w3))) for w1, w2, w3 in self._rows]

    def act(self, x1: float, x2: float) -> float:
        """θ in degrees for one observation."""
        v = self._out
        z = v[N_HIDDEN] + sum(vi * yi for vi, yi in zip(v, self._hidden(x1, x2)))
        return SWING_LIMIT_DEG * math.tanh(z)

    def gradient(self, x1: float, x2: float) -> np.ndarray:
        """∂θ/∂(genome) (21,) at one observation, by backpropagation."""
        y = self._hidden(x1, x2)
        v = self._out
        z = v[N_HIDDEN] + sum(vi * yi for vi, yi in zip(v, y))
        d_z = SWING_LIMIT_DEG * (1.0 - math.tanh(z) ** 2)
        grad = []
        for vi, yi in zip(v, y):
            d = d_z * vi * yi * (1 - yi)
            grad.extend((d * x1, d * x2, d))
        grad.extend(d_z * yi for yi in y)
        grad.append(d_z)
        return np.array(grad)

    def apply_update(self, delta_genome: np.ndarray) -> None:
        """Add ``delta_genome`` (21,) to the weights."""
        g = self.genome() + np.asarray(delta_genome, dtype=float)
        self.w_hidden = g[:3 * N_HIDDEN].reshape(N_HIDDEN, 3)
        self.w_out = g[3 * N_HIDDEN:]
        self._rows = self.w_hidden.tolist()
        self._out = self.w_out.tolist()

    def export(self) -> dict:
        """Named arrays for results and plots."""
        return {"hidden_weights": self.w_hidden.copy(), "output_weights": self.w_out.copy()}
