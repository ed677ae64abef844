"""The 5-layer neural fuzzy action network (ASN) of GAFRL (paper §3.3.2, §5.1, Fig. 5).

Layers: 1) the 2 inputs (normalised Δzmp and Δżmp); 2) 5 triangular MFs per input, NM NS ZE
PS PM, feet at the neighbouring centres and shoulders outside; 3) the 25 rules of Table 3,
strength = **product** of the two memberships; 4) the 7 consequent labels NB … PB, each the
**sum** of the strengths of its rules; 5) the centre of area Σ c_k u_k / Σ u_k (degrees).

The genome is the 17 centres ``(a_1..a_5, b_1..b_5, c_1..c_7)`` in real-valued encoding.
Decoding **sorts** each group, so any genome gives ordered MFs.

``OddFuzzyActionNetwork`` (actor kind "fuzzy-odd", a robust-protocol option, not the paper's)
decodes the same genome into mirrored centres, so that θ(−Δzmp, −Δżmp) = −θ(Δzmp, Δżmp)
and θ(0, 0) = 0, as for a linear law: Table 3 is antisymmetric (label k at (i, j), label
6 − k at (4 − i, 4 − j)), so mirrored input and output centres give an odd surface.
"""

from __future__ import annotations


import numpy as np

from biped_marl.fuzzy_sets import memberships, partition_scalar, table_inference_scalar
from .policy import GenomePolicy
from .paper import (INITIAL_INPUT_CENTRES, INITIAL_OUTPUT_CENTRES_DEG, TABLE3_RULES)

N_IN, N_OUT = 5, 7
GENOME_SIZE = 2 * N_IN + N_OUT
"""17 genes: 5 + 5 input centres, 7 output centres."""
GENE_SCALE = np.concatenate([np.full(2 * N_IN, 0.1), np.full(N_OUT, 1.0)])
"""Mutation scale per gene: U(−1, 1) degrees on an output centre; on an input centre the
same fraction of its range (2 units of a normalised input against 20° of output: 0.1)."""
_RULE_ONEHOT = np.eye(N_OUT)[TABLE3_RULES.reshape(-1)]  # (25, 7): layer 3 → layer 4


def expert_genome() -> np.ndarray:
    """The initial genome of §5.1: Table 3's MFs."""
    return np.concatenate([INITIAL_INPUT_CENTRES, INITIAL_INPUT_CENTRES,
                           INITIAL_OUTPUT_CENTRES_DEG])


def gain_matched_genome(k1: float, k2: float, reach_deg: float | None = None) -> np.ndarray:
    """Table 3's rules with each input's centres stretched so that the surface's local gains
    at the origin are (k1, k2), degrees per normalised unit.

    Table 3's label at (i, j) is 7 − i − j (clipped to NB … PB). With ``reach_deg`` None its
    output centres stay, 3.3° apart, so with input steps 3.3/k1 and 3.3/k2 the surface is the
    linear law θ = −(k1·Δzmp + k2·Δżmp) exactly on the inner cells (|Δzmp| ≤ 3.3/k1,
    |Δżmp| ≤ 3.3/k2), within 0.1° (Table 3's outer centres are ±10°, not ±9.9°) out to the
    next centres, and flat beyond: along each input alone it stops at ±6.6°. The expert's
    steps are 0.5, its gains 6.6 in both inputs. The robust protocol's ``--start law``
    starts a fuzzy search here.

    With ``reach_deg`` R the output centres are R/2 apart and clipped to ±R, the input steps
    (R/2)/k1 and (R/2)/k2: the surface is the law clipped to ±R at every node of the rule
    grid, exact on every cell that the law's saturation line does not cross, and it reaches
    ±R along each input alone (``--start law-wide``, R the swing limit 10°)."""
    gains = np.array([k1, k2], dtype=float)
    if not (np.all(np.isfinite(gains)) and np.all(gains > 0)):
        raise ValueError(f"gain_matched_genome needs two finite gains > 0 (°/unit), got "
                         f"({k1!r}, {k2!r})")
    if reach_deg is None:
        step_deg = float(INITIAL_OUTPUT_CENTRES_DEG[4] - INITIAL_OUTPUT_CENTRES_DEG[3])
        outputs = INITIAL_OUTPUT_CENTRES_DEG
    elif np.isfinite(reach_deg) and reach_deg > 0:
        step_deg = reach_deg / 2
        outputs = np.clip(step_deg * np.arange(-3.0, 4.0), -reach_deg, reach_deg)
    else:
        raise ValueError(f"gain_matched_genome: reach_deg must be a finite angle > 0 "
                         f"(degrees) or None, got {reach_deg!r}")
    stretch = step_deg / INITIAL_INPUT_CENTRES[3] / gains  # expert gain / wanted gain
    return np.concatenate([INITIAL_INPUT_CENTRES * stretch[0],
                           INITIAL_INPUT_CENTRES * stretch[1], outputs])


class FuzzyActionNetwork(GenomePolicy):
    """A Table 3 ASN with given MF centres; maps observations (..., 2) to θ (..., 1) in degrees."""

    kind = "fuzzy"
    GENE_SCALE = GENE_SCALE

    def __init__(self, input1_centres, input2_centres, output_centres_deg) -> None:
        self.c1 = np.sort(np.asarray(input1_centres, dtype=float))
        self.c2 = np.sort(np.asarray(input2_centres, dtype=float))
        self.c_out = np.sort(np.asarray(output_centres_deg, dtype=float))
        if self.c1.shape != (N_IN,) or self.c2.shape != (N_IN,) or self.c_out.shape != (N_OUT,):
            raise ValueError("FuzzyActionNetwork needs 5 + 5 input and 7 output centres, got "
                             f"{self.c1.shape}, {self.c2.shape}, {self.c_out.shape}")
        if not (np.all(np.isfinite(self.c1)) and np.all(np.isfinite(self.c2))
                and np.all(np.isfinite(self.c_out))):
            raise ValueError("FuzzyActionNetwork centres must be finite")
        self._refresh()

    def _refresh(self) -> None:
        self._c1 = self.c1.tolist()
        self._c2 = self.c2.tolist()
        self._rule_values = self.c_out[TABLE3_RULES].tolist()
        self._rule_labels = TABLE3_RULES.tolist()

    # -------------------------------------------------------------- genome
    @classmethod
    def from_genome(cls, genome) -> "FuzzyActionNetwork":
        """Decode a 17-gene genome (sorting each group)."""
        g = np.asarray(genome, dtype=float)
        if g.shape != (GENOME_SIZE,):
            raise ValueError(f"ASN genome must have shape ({GENOME_SIZE},), got {g.shape}")
        return cls(g[:N_IN], g[N_IN:2 * N_IN], g[2 * N_IN:])

    def genome(self) -> np.ndarray:
        """The 17 (sorted) centres."""
        return np.concatenate([self.c1, self.c2, self.c_out])

    # -------------------------------------------------------------- inference
    def __call__(self, obs) -> np.ndarray:
        """θ in degrees, shape (..., 1), for observations (..., 2). Vectorised."""
        x = np.asarray(obs, dtype=float)
        if x.shape[-1] != 2:
            raise ValueError(f"ASN observations must end in 2 values, got shape {x.shape}")
        strength = self.rule_strengths(x)
        u = strength.reshape(*strength.shape[:-2], 25) @ _RULE_ONEHOT
        out = (u @ self.c_out) / np.maximum(u.sum(axis=-1), 1e-12)
        return out[..., None]

    def rule_strengths(self, obs) -> np.ndarray:
        """Layer 3: product-t-norm strengths (..., 5, 5)."""
        x = np.asarray(obs, dtype=float)
        mu1 = memberships(x[..., 0], self.c1)
        mu2 = memberships(x[..., 1], self.c2)
        return mu1[..., :, None] * mu2[..., None, :]

    def act(self, x1: float, x2: float) -> float:
        """θ in degrees for one observation, in plain floats (the per-step fast path)."""
        return table_inference_scalar(x1, x2, self._c1, self._c2, self._rule_values)

    # -------------------------------------------------------------- gradients (FRL)
    def gradient(self, x1: float, x2: float) -> np.ndarray:
        """∂θ/∂(genome) (17,) at one observation: the input and output centre gradients."""
        grad = [0.0] * GENOME_SIZE
        i, wi = partition_scalar(x1, self._c1)
        j, wj = partition_scalar(x2, self._c2)
        rules = self._rule_labels
        values = self._rule_values
        # layer 4 / 5: the four active rules' strengths go to their labels (Σ u = 1)
        for (ri, rj, strength) in ((i, j, (1 - wi) * (1 - wj)), (i, j + 1, (1 - wi) * wj),
                                   (i + 1, j, wi * (1 - wj)), (i + 1, j + 1, wi * wj)):
            grad[2 * N_IN + rules[ri][rj]] += strength
        lo, hi = self._c1[i], self._c1[i + 1]
        if lo < x1 < hi:
            d_out = ((1 - wj) * (values[i + 1][j] - values[i][j])
                     + wj * (values[i + 1][j + 1] - values[i][j + 1]))
            width2 = (hi - lo) ** 2
            grad[i] = d_out * (x1 - hi) / width2
            grad[i + 1] = -d_out * (x1 - lo) / width2
        lo, hi = self._c2[j], self._c2[j + 1]
        if lo < x2 < hi:
            d_out = ((1 - wi) * (values[i][j + 1] - values[i][j])
                     + wi * (values[i + 1][j + 1] - values[i + 1][j]))
            width2 = (hi - lo) ** 2
            grad[N_IN + j] = d_out * (x2 - hi) / width2
            grad[N_IN + j + 1] = -d_out * (x2 - lo) / width2
        return np.array(grad)

    def apply_update(self, delta_genome: np.ndarray) -> None:
        """Add ``delta_genome`` (17,) to the centres, then re-sort each group."""
        g = self.genome() + np.asarray(delta_genome, dtype=float)
        self.c1, self.c2, self.c_out = (np.sort(g[:N_IN]), np.sort(g[N_IN:2 * N_IN]),
                                        np.sort(g[2 * N_IN:]))
        self._refresh()

    def export(self) -> dict:
        """Named arrays for results and plots."""
        return {"input1_centres": self.c1.copy(), "input2_centres": self.c2.copy(),
                "output_centres_deg": self.c_out.copy(), "rule_table": TABLE3_RULES.copy()}


def mirrored(centres: np.ndarray) -> np.ndarray:
    """Sorted centres made symmetric about zero: (c − reversed(c)) / 2, so the middle centre is
    0 and c_k = −c_(n+1−k); sorted centres stay sorted."""
    c = np.sort(np.asarray(centres, dtype=float))
    return (c - c[::-1]) / 2.0


class OddFuzzyActionNetwork(FuzzyActionNetwork):
    """The ASN with its input and output centres mirrored about zero (``mirrored``): an odd
    control surface, θ(−x) = −θ(x), with no command at zero error. Any 17-gene genome
    decodes; the genes' symmetric part is ignored."""

    kind = "fuzzy-odd"

    def __init__(self, input1_centres, input2_centres, output_centres_deg) -> None:
        super().__init__(mirrored(input1_centres), mirrored(input2_centres),
                         mirrored(output_centres_deg))

    def apply_update(self, delta_genome: np.ndarray) -> None:
        """Add ``delta_genome`` (17,) to the centres, then mirror each group again."""
        g = self.genome() + np.asarray(delta_genome, dtype=float)
        self.c1, self.c2, self.c_out = (mirrored(g[:N_IN]), mirrored(g[N_IN:2 * N_IN]),
                                        mirrored(g[2 * N_IN:]))
        self._refresh()
