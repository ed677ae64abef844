"""TD critics (action evaluation networks): the 3-layer AHC critic and the 5-layer fuzzy critic.

Both offer ``value(x)``, ``td_error(x, r, x_next, start, failed)`` (r̂ without learning, for a
critic frozen during GA evaluation) and ``update(...)`` (learn, return r̂). ``x`` is the
agent's observation [Δzmp, Δżmp] normalised to [-1, 1]; ``start`` and ``failed`` are the
cases of Eq. 3, and ``failed`` is the env's termination.
"""

from __future__ import annotations

import math

import numpy as np

from biped_marl.fuzzy_sets import memberships, partition_scalar, table_inference_scalar
from .paper import (BETA, BETA_H, CRITIC_HIDDEN_UNITS, CRITIC_INIT_RANGE, EVAL_INPUT_CENTRES,
                    EVAL_OUTPUT_VALUES, GAMMA, TABLE4_RULES)


class TDCritic:
    """What both critics share: r̂ of Eq. 3 from their ``value`` and ``gamma``."""

    gamma: float

    def value(self, x) -> float:
        """The predicted discounted reinforcement at state ``x``."""
        raise NotImplementedError

    def td_error(self, x, r: float, x_next, start: bool = False, failed: bool = False,
                 value_x: float | None = None) -> float:
        """r̂[t+1] of Eq. 3, both v terms with the weights of time t; the critic is not
        changed. ``value_x``: ``value(x)`` when the caller has it already (the same bits)."""
        if start:
            return 0.0
        v = self.value(x) if value_x is None else value_x
        if failed:
            return float(r) - v
        return float(r) + self.gamma * self.value(x_next) - v


def _sgn(v: float) -> float:
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


class AHCCritic(TDCritic):
    """Anderson's 3-layer critic, exactly per Eqs. 3–6 (paper §3.3.1; Anderson 1987,
    "Strategy learning with multilayer connectionist representations").

    Inputs ``x = [x1, x2, 1]`` (a bias input), 5 sigmoid hidden units ``y_i = g(Σ_j a_ij x_j)``,
    and ``v = Σ_i b_i x_i + Σ_i c_i y_i``. Double time dependence: both v terms of r̂ use the
    weights of time t, and ``sgn(c_i[t])`` is taken before c is updated.
    """

    kind = "nn"

    def __init__(self, a, b, c, gamma: float = GAMMA, beta: float = BETA,
                 beta_h: float = BETA_H) -> None:
        a = np.array(a, dtype=float).reshape(CRITIC_HIDDEN_UNITS, 3)
        b = np.array(b, dtype=float).reshape(3)
        c = np.array(c, dtype=float).reshape(CRITIC_HIDDEN_UNITS)
        for name, value in (("gamma", gamma), ("beta", beta), ("beta_h", beta_h)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"AHCCritic.{name} must be a finite number >= 0, got {value!r}")
        if gamma > 1:
            raise ValueError(f"AHCCritic.gamma must lie in [0, 1], got {gamma}")
        self.gamma, self.beta, self.beta_h = float(gamma), float(beta), float(beta_h)
        # plain floats: a 5-unit network is faster in Python than in numpy
        self._a_rows, self._b_list, self._c_list = a.tolist(), b.tolist(), c.tolist()

    a = property(lambda self: np.array(self._a_rows), doc="Hidden weights a_ij (5, 3).")
    b = property(lambda self: np.array(self._b_list), doc="Input-to-output weights b_i (3,).")
    c = property(lambda self: np.array(self._c_list), doc="Hidden-to-output weights c_i (5,).")

    @classmethod
    def random(cls, rng: np.random.Generator, **kwargs) -> "AHCCritic":
        """Weights uniform in CRITIC_INIT_RANGE (§5.1), drawn from ``rng``."""
        lo, hi = CRITIC_INIT_RANGE
        n = CRITIC_HIDDEN_UNITS
        return cls(rng.uniform(lo, hi, (n, 3)), rng.uniform(lo, hi, 3), rng.uniform(lo, hi, n),
                   **kwargs)

    def _hidden(self, x1: float, x2: float) -> list[float]:
        return [1.0 / (1.0 + math.exp(-(a1 * x1 + a2 * x2 + a3))) for a1, a2, a3 in self._a_rows]

    def value(self, x) -> float:
        """v[t, t]: the predicted discounted reinforcement at state ``x``."""
        x1, x2 = float(x[0]), float(x[1])
        b = self._b_list
        v = b[0] * x1 + b[1] * x2 + b[2]
        for y, c in zip(self._hidden(x1, x2), self._c_list):
            v += c * y
        return v

    def update(self, x, r: float, x_next, start: bool = False, failed: bool = False) -> float:
        """Apply Eqs. 4–6 for one transition and return r̂[t+1]."""
        r_hat = self.td_error(x, r, x_next, start, failed)
        if r_hat == 0.0:
            return r_hat
        x1, x2 = float(x[0]), float(x[1])
        xb = (x1, x2, 1.0)
        y = self._hidden(x1, x2)
        step, step_h = self.beta * r_hat, self.beta_h * r_hat
        sign_c = [_sgn(c) for c in self._c_list]  # sgn(c_i[t]), before c changes
        self._b_list = [b + step * xi for b, xi in zip(self._b_list, xb)]            # Eq. 4
        self._c_list = [c + step * yi for c, yi in zip(self._c_list, y)]             # Eq. 5
        self._a_rows = [[a + step_h * yi * (1 - yi) * s * xj for a, xj in zip(row, xb)]
                        for row, yi, s in zip(self._a_rows, y, sign_c)]              # Eq. 6
        return r_hat

    def to_dict(self) -> dict:
        """Plain arrays, for checkpoints and shipping to workers."""
        return {"kind": self.kind, "a": self.a.copy(), "b": self.b.copy(), "c": self.c.copy(),
                "gamma": self.gamma, "beta": self.beta, "beta_h": self.beta_h}

    @classmethod
    def from_dict(cls, data: dict) -> "AHCCritic":
        """Inverse of :meth:`to_dict`."""
        return cls(data["a"], data["b"], data["c"], data["gamma"], data["beta"], data["beta_h"])

    def export(self) -> dict:
        """Named arrays for results and plots."""
        return {"hidden_weights_a": self.a.copy(), "direct_weights_b": self.b.copy(),
                "output_weights_c": self.c.copy()}


def table4_initial_values(feedback: str, gamma: float = GAMMA) -> np.ndarray:
    """Initial consequent values (3, 3) of the fuzzy critic, on its return's scale.

    A rule's label value ``e`` in [−1, 1] (Very Bad … Very Good) is the reinforcement a state
    of that kind keeps earning; its discounted return is ``r / (1 − γ)``. Fuzzy feedback earns
    ``r = e``; crisp feedback (0 or −1) earns ``r = (e − 1) / 2``, so Very Good maps to 0 and
    Very Bad to −1/(1 − γ). The two scales differ by up to 1/(1 − γ).
    """
    labels = EVAL_OUTPUT_VALUES[TABLE4_RULES]
    if feedback == "fuzzy":
        return labels / (1.0 - gamma)
    if feedback == "crisp":
        return (labels - 1.0) / 2.0 / (1.0 - gamma)
    raise ValueError(f"feedback must be 'crisp' or 'fuzzy', got {feedback!r}")


class FuzzyCritic(TDCritic):
    """5-layer fuzzy critic on (|x1|, |x2|), initialised from Table 4 (types B and C).

    Layers: the inputs' magnitudes; Zero / Small / Big MFs at 0, 0.5, 1; 9 product-t-norm
    rules; their consequent values q (3, 3); the normalised weighted sum v = Σ w̄_k q_k. TD
    learning moves each consequent by ``β · r̂ · w̄_k`` (the normalised firing strength at x[t]).
    """

    kind = "fuzzy"

    def __init__(self, values, gamma: float = GAMMA, beta: float = BETA) -> None:
        self.q = np.array(values, dtype=float).reshape(3, 3)
        if not (0 <= gamma <= 1 and beta >= 0 and np.all(np.isfinite(self.q))):
            raise ValueError("FuzzyCritic: gamma must lie in [0, 1], beta >= 0, values finite")
        self.gamma, self.beta = float(gamma), float(beta)
        self._centres = EVAL_INPUT_CENTRES.tolist()
        self._q_rows = self.q.tolist()

    @classmethod
    def from_table4(cls, feedback: str, gamma: float = GAMMA, beta: float = BETA) -> "FuzzyCritic":
        """The Table 4 initialisation for the given feedback ("crisp" or "fuzzy")."""
        return cls(table4_initial_values(feedback, gamma), gamma, beta)

    def firing(self, x) -> np.ndarray:
        """Normalised rule firing strengths (3, 3) at state ``x``."""
        i, wi = partition_scalar(min(abs(float(x[0])), 1.0), self._centres)
        j, wj = partition_scalar(min(abs(float(x[1])), 1.0), self._centres)
        w = np.zeros((3, 3))
        w[i, j] = (1 - wi) * (1 - wj)
        w[i, j + 1] = (1 - wi) * wj
        w[i + 1, j] = wi * (1 - wj)
        w[i + 1, j + 1] = wi * wj
        return w

    def value(self, x) -> float:
        """The predicted discounted reinforcement at state ``x``."""
        return table_inference_scalar(min(abs(float(x[0])), 1.0), min(abs(float(x[1])), 1.0),
                                      self._centres, self._centres, self._q_rows)

    def values(self, xs) -> np.ndarray:
        """Vectorised value over a batch of states (..., 2)."""
        x = np.abs(np.asarray(xs, dtype=float))
        m1 = memberships(np.minimum(x[..., 0], 1.0), EVAL_INPUT_CENTRES)
        m2 = memberships(np.minimum(x[..., 1], 1.0), EVAL_INPUT_CENTRES)
        return np.einsum("...i,...j,ij->...", m1, m2, self.q)

    def update(self, x, r: float, x_next, start: bool = False, failed: bool = False) -> float:
        """Move the consequents by β·r̂·w̄(x[t]) and return r̂[t+1]."""
        r_hat = self.td_error(x, r, x_next, start, failed)
        if r_hat != 0.0:
            self.q = self.q + self.beta * r_hat * self.firing(x)
            self._q_rows = self.q.tolist()
        return r_hat

    def to_dict(self) -> dict:
        """Plain arrays, for checkpoints and shipping to workers."""
        return {"kind": self.kind, "q": self.q.copy(), "gamma": self.gamma, "beta": self.beta}

    @classmethod
    def from_dict(cls, data: dict) -> "FuzzyCritic":
        """Inverse of :meth:`to_dict`."""
        return cls(data["q"], data["gamma"], data["beta"])

    def export(self) -> dict:
        """Named arrays for results and plots."""
        return {"consequent_values": self.q.copy(), "rule_table": TABLE4_RULES.copy(),
                "input_centres": EVAL_INPUT_CENTRES.copy()}


def critic_from_dict(data: dict):
    """Rebuild either critic from its ``to_dict()``."""
    kinds = {"nn": AHCCritic, "fuzzy": FuzzyCritic}
    if data.get("kind") not in kinds:
        raise ValueError(f"unknown critic kind {data.get('kind')!r}; expected one of "
                         f"{sorted(kinds)}")
    return kinds[data["kind"]].from_dict(data)
