"""A multilayer perceptron actor: the deterministic policy of an outside learner (PPO).

It maps an agent's observation (any length: the paper's 2 inputs or the full observation)
through tanh hidden layers to a linear output m, the Gaussian mean of a stochastic policy,
then turns m into an action in the box [low, high] (degrees) as RLlib's module-to-env
connector does: with ``squash`` (a policy trained on normalised actions, RLlib's default)
``a = clip(low + (clip(m, −1, 1) + 1) · (high − low) / 2, low, high)``; without it (a policy
trained in the box's units) ``a = clip(m, low, high)``. This is the mean action, without torch.

The genome is self-describing, so that a policy file holds nothing but numbers:
``[L, n_0, …, n_L, squash (1 or 0), W_1 (n_1 × n_0, row-major), b_1, …, W_L, b_L, low (n_L),
high (n_L)]``, L the number of weight layers. The products run one input at a time in a fixed order and
tanh goes through libm, so the bits do not depend on the CPU's SIMD level
(``biped_marl.fixed_order``).
"""

from __future__ import annotations

import math

import numpy as np

from .policy import GenomePolicy

MAX_LAYERS = 8
"""Weight layers an MLP genome may declare (a bound on what a file can ask for)."""
MAX_WIDTH = 1024
"""Units a layer may declare."""


def _header(genome: np.ndarray) -> list[int]:
    """The layer sizes ``[n_0, …, n_L]`` a genome declares; ValueError if malformed."""
    if genome.ndim != 1 or genome.size < 3:
        raise ValueError(f"MLP actor genome must be a flat array of at least 3 numbers, got "
                         f"shape {genome.shape}")
    layers = genome[0]
    if layers != int(layers) or not 1 <= int(layers) <= MAX_LAYERS:
        raise ValueError(f"MLP actor genome starts with its layer count, an integer in "
                         f"[1, {MAX_LAYERS}]; got {layers!r}")
    sizes = genome[1:2 + int(layers)]
    if sizes.size != int(layers) + 1 or any(s != int(s) or not 1 <= s <= MAX_WIDTH
                                            for s in sizes):
        raise ValueError(f"MLP actor genome declares {int(layers)} layers, so {int(layers) + 1} "
                         f"sizes (integers in [1, {MAX_WIDTH}]) must follow; got {sizes.tolist()}")
    return [int(s) for s in sizes]


def genome_size(sizes: list[int]) -> int:
    """Genes of an MLP with layer sizes ``[n_0, …, n_L]``: header, squash flag, weights,
    biases, bounds."""
    weights = sum(n_out * (n_in + 1) for n_in, n_out in zip(sizes[:-1], sizes[1:]))
    return 2 + len(sizes) + weights + 2 * sizes[-1]


class MlpActor(GenomePolicy):
    """tanh hidden layers, a linear mean, turned into an action of the box."""

    kind = "mlp"
    GENE_SCALE = np.zeros(0)

    def __init__(self, weights: list, biases: list, low, high, squash: bool = True) -> None:
        self.squash = bool(squash)
        self.weights = [np.array(w, dtype=float) for w in weights]
        self.biases = [np.array(b, dtype=float) for b in biases]
        self.low = np.array(low, dtype=float).reshape(-1)
        self.high = np.array(high, dtype=float).reshape(-1)
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or b.shape != (w.shape[0],):
                raise ValueError(f"MLP actor layer {i}: weights must be (out, in) and biases "
                                 f"(out,), got {w.shape} and {b.shape}")
            if i and w.shape[1] != self.weights[i - 1].shape[0]:
                raise ValueError(f"MLP actor layer {i} takes {w.shape[1]} inputs, but layer "
                                 f"{i - 1} gives {self.weights[i - 1].shape[0]}")
        n_out = self.weights[-1].shape[0]
        if self.low.shape != (n_out,) or self.high.shape != (n_out,):
            raise ValueError(f"MLP actor bounds must have the output's size {n_out}, got "
                             f"{self.low.shape} and {self.high.shape}")
        arrays = self.weights + self.biases + [self.low, self.high]
        if not all(np.all(np.isfinite(a)) for a in arrays) or np.any(self.low >= self.high):
            raise ValueError("MLP actor weights and bounds must be finite, with low < high")
        self.input_size = self.weights[0].shape[1]
        self.output_size = n_out

    @classmethod
    def from_genome(cls, genome) -> "MlpActor":
        """Decode a self-describing genome (module docstring)."""
        g = np.asarray(genome, dtype=float)
        sizes = _header(g)
        if g.size != genome_size(sizes):
            raise ValueError(f"MLP actor genome of sizes {sizes} must have "
                             f"{genome_size(sizes)} numbers, got {g.size}")
        at = 1 + len(sizes)
        if g[at] not in (0.0, 1.0):
            raise ValueError(f"MLP actor genome: the squash flag after the sizes must be 1 or "
                             f"0, got {g[at]!r}")
        squash = g[at] == 1.0
        at += 1
        weights, biases = [], []
        for n_in, n_out in zip(sizes[:-1], sizes[1:]):
            weights.append(g[at:at + n_in * n_out].reshape(n_out, n_in))
            at += n_in * n_out
            biases.append(g[at:at + n_out])
            at += n_out
        return cls(weights, biases, g[at:at + sizes[-1]], g[at + sizes[-1]:], squash)

    def genome(self) -> np.ndarray:
        """The self-describing genome."""
        sizes = [self.input_size] + [w.shape[0] for w in self.weights]
        parts = [np.array([len(self.weights), *sizes, float(self.squash)], dtype=float)]
        for w, b in zip(self.weights, self.biases):
            parts += [w.reshape(-1), b]
        return np.concatenate(parts + [self.low, self.high])

    def mean(self, obs) -> np.ndarray:
        """The network's output before clipping (the normalised mean action)."""
        h = np.asarray(obs, dtype=float).reshape(-1)
        if h.size != self.input_size:
            raise ValueError(f"MLP actor takes {self.input_size} observation values, got "
                             f"{h.size}")
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            out = b.copy()
            for j in range(w.shape[1]):  # one input at a time: elementwise, fixed order
                out += w[:, j] * h[j]
            h = out if i == last else np.array([math.tanh(v) for v in out.tolist()])
        return h

    def box_action(self, obs) -> np.ndarray:
        """The action in the box's units (degrees, float64) for one observation."""
        m = self.mean(obs)
        if self.squash:
            m = self.low + (np.clip(m, -1.0, 1.0) + 1.0) * (self.high - self.low) / 2.0
        return np.clip(m, self.low, self.high)

    def action(self, obs) -> np.ndarray:
        """The env action (float32, the box's shape) for one observation."""
        return self.box_action(obs).astype(np.float32)

    def act(self, x1: float, x2: float) -> float:
        """The first action component for a 2-input observation (degrees)."""
        return float(self.box_action([x1, x2])[0])
