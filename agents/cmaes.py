"""A small CMA-ES, the baseline a practitioner would pick for a 17-gene controller.

(μ/μ_w, λ)-CMA-ES with cumulative step-size adaptation, rank-one and rank-μ covariance updates
and positive recombination weights, as in Hansen, "The CMA Evolution Strategy: A Tutorial"
(2016), Table 1 and Fig. 6, with the tutorial's default parameters (α_cov = 2). A test checks
its convergence against pycma's on standard functions.

Why not pycma itself: its sampling and eigendecomposition go through numpy's LAPACK, whose
bits depend on the CPU's SIMD level, and its random numbers come from the global
``np.random``. Here every product and sum is a plain-float loop in a fixed order, the
eigendecomposition is a cyclic Jacobi in plain floats, and the samples come from the run's
``Generator``; the state is plain data. Genes are searched in units of their gene scale,
so one σ fits inputs and outputs alike.

The interface is the GA's: ``ask()`` gives the population (λ, genes), ``tell(fitness)``
(higher is better) updates the distribution and samples the next one.
"""

from __future__ import annotations

import math

import numpy as np

JACOBI_SWEEPS = 50
"""Upper bound on the Jacobi sweeps of one eigendecomposition (converges in about 10)."""


def _dot(a, b) -> float:
    return math.fsum(x * y for x, y in zip(a, b))


def jacobi_eigen(matrix) -> tuple[list[float], list[list[float]]]:
    """Eigenvalues and eigenvectors (columns of B) of a small symmetric matrix, by cyclic
    Jacobi rotations in plain floats: the same bits on every CPU."""
    a = [list(map(float, row)) for row in matrix]
    n = len(a)
    v = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    for _ in range(JACOBI_SWEEPS):
        off = math.fsum(a[i][j] * a[i][j] for i in range(n) for j in range(n) if i != j)
        scale = math.fsum(a[i][i] * a[i][i] for i in range(n))
        if off <= 1e-30 * max(scale, 1e-300):
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = a[p][q]
                if apq == 0.0:
                    continue
                theta = (a[q][q] - a[p][p]) / (2.0 * apq)
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):  # columns p and q
                    akp, akq = a[k][p], a[k][q]
                    a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
                for k in range(n):  # rows p and q
                    apk, aqk = a[p][k], a[q][k]
                    a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
                for k in range(n):
                    vkp, vkq = v[k][p], v[k][q]
                    v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    return [a[i][i] for i in range(n)], v


def default_parameters(n: int, population: int) -> dict:
    """The strategy parameters for ``n`` genes and λ = ``population`` (Hansen 2016, Table 1,
    positive weights only)."""
    mu = population // 2
    raw = [math.log((population + 1) / 2) - math.log(i + 1) for i in range(mu)]
    total = math.fsum(raw)
    weights = [w / total for w in raw]
    mueff = 1.0 / math.fsum(w * w for w in weights)
    cs = (mueff + 2) / (n + mueff + 5)
    damps = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
    return {"mu": mu, "weights": weights, "mueff": mueff, "cs": cs, "damps": damps, "cc": cc,
            "c1": c1, "cmu": cmu, "chi_n": chi_n}


class CMAES:
    """One agent's CMA-ES over real genomes, in units of ``gene_scale``."""

    def __init__(self, mean_genome, sigma: float, gene_scale, population: int,
                 rng: np.random.Generator) -> None:
        scale = np.asarray(gene_scale, dtype=float)
        mean = np.asarray(mean_genome, dtype=float) / scale
        if mean.ndim != 1 or scale.shape != mean.shape or not np.all(scale > 0):
            raise ValueError(f"CMAES: the mean genome and gene_scale must be 1-D of one length "
                             f"with positive scales, got {mean.shape} and {scale.shape}")
        if not (isinstance(population, int) and population >= 4):
            raise ValueError(f"CMAES: population must be an integer >= 4, got {population!r}")
        if not (math.isfinite(sigma) and sigma > 0):
            raise ValueError(f"CMAES: sigma must be > 0 (gene scales), got {sigma!r}")
        n = mean.size
        self.rng = rng
        self.gene_scale = scale
        self.lam = population
        self.params = default_parameters(n, population)
        self.mean = mean.tolist()
        self.sigma = float(sigma)
        self.cov = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        self.basis = [row[:] for row in self.cov]  # B: eigenvectors as columns
        self.axes = [1.0] * n  # D: square roots of the eigenvalues
        self.path_sigma = [0.0] * n
        self.path_c = [0.0] * n
        self.generation = 0
        self.population = self._sample()
        self.population[0] = np.asarray(self.mean) * self.gene_scale  # the start is walked too

    # ----------------------------------------------------------------- GA interface
    def ask(self) -> np.ndarray:
        """The current population (λ, genes), a copy."""
        return self.population.copy()

    def tell(self, fitness) -> np.ndarray:
        """Update the distribution from ``fitness`` (λ,), higher is better; sample and
        return the next population."""
        fit = np.asarray(fitness, dtype=float)
        if fit.shape != (self.lam,) or not np.all(np.isfinite(fit)):
            raise ValueError(f"fitness must be {self.lam} finite values, got shape {fit.shape}")
        p, n = self.params, len(self.mean)
        order = np.argsort(-fit, kind="stable")[:p["mu"]]
        points = [(self.population[i] / self.gene_scale).tolist() for i in order]
        steps = [[(x - m) / self.sigma for x, m in zip(point, self.mean)] for point in points]
        w = p["weights"]
        step_w = [math.fsum(w[k] * steps[k][j] for k in range(len(w))) for j in range(n)]
        self.mean = [m + self.sigma * s for m, s in zip(self.mean, step_w)]
        # C^(-1/2) · step_w = B · D^-1 · Bᵀ · step_w
        projected = [_dot([self.basis[i][j] for i in range(n)], step_w) / self.axes[j]
                     for j in range(n)]
        whitened = [_dot(self.basis[i], projected) for i in range(n)]
        cs, cc, mueff = p["cs"], p["cc"], p["mueff"]
        self.path_sigma = [(1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * z
                           for ps, z in zip(self.path_sigma, whitened)]
        norm_ps = math.sqrt(_dot(self.path_sigma, self.path_sigma))
        self.generation += 1
        h_sigma = norm_ps / math.sqrt(1 - (1 - cs) ** (2 * self.generation)) \
            < (1.4 + 2 / (n + 1)) * p["chi_n"]
        self.path_c = [(1 - cc) * pc + (math.sqrt(cc * (2 - cc) * mueff) * s if h_sigma else 0.0)
                       for pc, s in zip(self.path_c, step_w)]
        c1, cmu = p["c1"], p["cmu"]
        lost = 0.0 if h_sigma else c1 * cc * (2 - cc)
        keep = 1 - c1 - cmu * math.fsum(w) + lost
        self.cov = [[keep * self.cov[i][j] + c1 * self.path_c[i] * self.path_c[j]
                     + cmu * math.fsum(w[k] * steps[k][i] * steps[k][j] for k in range(len(w)))
                     for j in range(n)] for i in range(n)]
        for i in range(n):  # exact symmetry
            for j in range(i):
                self.cov[i][j] = self.cov[j][i]
        self.sigma *= math.exp(cs / p["damps"] * (norm_ps / p["chi_n"] - 1))
        values, self.basis = jacobi_eigen(self.cov)
        self.axes = [math.sqrt(max(v, 1e-300)) for v in values]
        self.population = self._sample()
        return self.ask()

    def _sample(self) -> np.ndarray:
        n = len(self.mean)
        z = self.rng.standard_normal((self.lam, n)).tolist()
        rows = []
        for zk in z:
            scaled = [d * x for d, x in zip(self.axes, zk)]
            rows.append([m + self.sigma * _dot(self.basis[i], scaled)
                         for i, m in enumerate(self.mean)])
        return np.array(rows) * self.gene_scale

    # ----------------------------------------------------------------- checkpoints
    def to_dict(self) -> dict:
        """The whole state as plain data (lists, floats, the Generator's state)."""
        return {"kind": "cmaes", "mean": list(self.mean), "sigma": self.sigma,
                "cov": [row[:] for row in self.cov], "basis": [row[:] for row in self.basis],
                "axes": list(self.axes), "path_sigma": list(self.path_sigma),
                "path_c": list(self.path_c), "generation": self.generation,
                "population": self.population.copy(), "gene_scale": self.gene_scale.copy(),
                "rng_state": self.rng.bit_generator.state}

    @classmethod
    def from_dict(cls, data: dict) -> "CMAES":
        """Inverse of :meth:`to_dict` (the Generator resumes where it stopped)."""
        bit_generator = getattr(np.random, data["rng_state"]["bit_generator"])()
        bit_generator.state = data["rng_state"]
        es = cls.__new__(cls)
        es.rng = np.random.Generator(bit_generator)
        es.gene_scale = np.asarray(data["gene_scale"], dtype=float)
        es.population = np.asarray(data["population"], dtype=float)
        es.lam = es.population.shape[0]
        es.mean = [float(x) for x in data["mean"]]
        es.params = default_parameters(len(es.mean), es.lam)
        es.sigma = float(data["sigma"])
        es.cov = [[float(x) for x in row] for row in data["cov"]]
        es.basis = [[float(x) for x in row] for row in data["basis"]]
        es.axes = [float(x) for x in data["axes"]]
        es.path_sigma = [float(x) for x in data["path_sigma"]]
        es.path_c = [float(x) for x in data["path_c"]]
        es.generation = int(data["generation"])
        return es
