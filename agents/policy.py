"""What every genome-encoded policy shares: its gene scale and plain-dict serialisation."""

from __future__ import annotations

import numpy as np


class GenomePolicy:
    """Base of the actors. Subclasses set ``kind`` and ``GENE_SCALE`` and implement
    ``from_genome`` and ``genome``."""

    kind = ""
    GENE_SCALE: np.ndarray = np.zeros(0)

    @classmethod
    def gene_scale(cls) -> np.ndarray:
        """Per-gene mutation scale (the GA's, and the FRL learning-rate units)."""
        return cls.GENE_SCALE.copy()

    def to_dict(self) -> dict:
        """Plain arrays, for checkpoints and shipping to workers."""
        return {"kind": self.kind, "genome": self.genome()}

    def action(self, obs) -> np.ndarray:
        """The env action for one observation: θ (degrees) from its first two values, as
        the float32 array of shape (1,) that the swing action takes."""
        return np.array([self.act(float(obs[0]), float(obs[1]))], np.float32)

    @classmethod
    def from_dict(cls, data: dict):
        """Inverse of :meth:`to_dict`."""
        return cls.from_genome(data["genome"])
