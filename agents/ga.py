"""The real-coded genetic algorithm of GAFRL (paper §3.3.2, §5.1).

It runs on the driver: it takes fitness values in and gives genomes out, and never touches an
env. Per generation:

- **elitism**: the ``elite`` best genomes pass unchanged;
- **selection**: binary tournament (two random individuals, the fitter wins), which only
  needs the fitness order, so the scale of 1/|r̂| does not matter;
- **crossover** with probability 0.9 (§5.1) per pair: one-point, at a random site;
- **mutation** with probability 0.1 (§5.1) per child: one random site gets ``U(−1, 1)``
  times that gene's scale (1° on an output centre; see each policy's ``gene_scale``).

Every draw comes from the Generator passed in, so the same seed gives the same populations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .paper import CROSSOVER_PROBABILITY, MUTATION_PROBABILITY, MUTATION_RANGE, POPULATION


@dataclass(frozen=True)
class GAConfig:
    """GA parameters; the defaults are the paper's (§5.1)."""

    population: int = POPULATION
    """Population size POP."""
    crossover_probability: float = CROSSOVER_PROBABILITY
    """Probability that a pair of parents is crossed over."""
    mutation_probability: float = MUTATION_PROBABILITY
    """Probability that a child is mutated at one site."""
    mutation_range: float = MUTATION_RANGE
    """A mutation adds U(−range, range) times the gene's scale."""
    elite: int = 1
    """Best genomes copied unchanged into the next generation."""
    init_noise: float = 0.1
    """Spread of the perturbations around an expert genome, in gene-scale units."""

    def __post_init__(self) -> None:
        if not isinstance(self.population, int) or self.population < 2:
            raise ValueError(f"GAConfig.population must be an integer >= 2, got "
                             f"{self.population!r}")
        for name in ("crossover_probability", "mutation_probability"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise ValueError(f"GAConfig.{name} must lie in [0, 1], got {value!r}")
        if not (0 <= self.elite < self.population):
            raise ValueError(f"GAConfig.elite must lie in [0, population), got {self.elite}")
        if not (math.isfinite(self.mutation_range) and self.mutation_range >= 0
                and math.isfinite(self.init_noise) and self.init_noise >= 0):
            raise ValueError("GAConfig.mutation_range and init_noise must be finite and >= 0")


class RealCodedGA:
    """One agent's population of real-valued genomes."""

    def __init__(self, config: GAConfig, gene_scale: np.ndarray, rng: np.random.Generator,
                 population: np.ndarray) -> None:
        pop = np.array(population, dtype=float)
        if pop.ndim != 2 or pop.shape[0] != config.population:
            raise ValueError(f"population must have shape ({config.population}, genes), got "
                             f"{pop.shape}")
        scale = np.asarray(gene_scale, dtype=float)
        if scale.shape != (pop.shape[1],):
            raise ValueError(f"gene_scale must have shape ({pop.shape[1]},), got {scale.shape}")
        self.config = config
        self.gene_scale = scale
        self.rng = rng
        self.population = pop
        self.generation = 0
        self.last_events = {"crossovers": 0, "pairs": 0, "mutations": 0, "children": 0}

    @classmethod
    def around_expert(cls, config: GAConfig, expert: np.ndarray, gene_scale: np.ndarray,
                      rng: np.random.Generator) -> "RealCodedGA":
        """GAFRL start: the expert genome plus small perturbations (the first is the expert)."""
        expert = np.asarray(expert, dtype=float)
        noise = rng.normal(0.0, config.init_noise, (config.population, expert.size))
        pop = expert[None, :] + noise * np.asarray(gene_scale)[None, :]
        pop[0] = expert
        return cls(config, gene_scale, rng, pop)

    @classmethod
    def random(cls, config: GAConfig, genes: int, low: float, high: float,
               gene_scale: np.ndarray, rng: np.random.Generator) -> "RealCodedGA":
        """GARL start: genomes uniform in [low, high]."""
        return cls(config, gene_scale, rng, rng.uniform(low, high, (config.population, genes)))

    def ask(self) -> np.ndarray:
        """The current population (P, genes), a copy."""
        return self.population.copy()

    def tell(self, fitness) -> np.ndarray:
        """Breed the next generation from ``fitness`` (P,), higher is better; return it."""
        fit = np.asarray(fitness, dtype=float)
        cfg = self.config
        if fit.shape != (cfg.population,) or not np.all(np.isfinite(fit)):
            raise ValueError(f"fitness must be {cfg.population} finite values, got shape "
                             f"{fit.shape}")
        order = np.argsort(-fit, kind="stable")
        rng, pop = self.rng, self.population
        children = [pop[i].copy() for i in order[:cfg.elite]]
        events = {"crossovers": 0, "pairs": 0, "mutations": 0, "children": 0}
        genes = pop.shape[1]
        while len(children) < cfg.population:
            mother, father = pop[self._tournament(fit)].copy(), pop[self._tournament(fit)].copy()
            events["pairs"] += 1
            if genes > 1 and rng.random() < cfg.crossover_probability:
                site = int(rng.integers(1, genes))
                mother[site:], father[site:] = father[site:].copy(), mother[site:].copy()
                events["crossovers"] += 1
            for child in (mother, father):
                if len(children) >= cfg.population:
                    break
                events["children"] += 1
                if rng.random() < cfg.mutation_probability:
                    site = int(rng.integers(genes))
                    child[site] += rng.uniform(-cfg.mutation_range, cfg.mutation_range) \
                        * self.gene_scale[site]
                    events["mutations"] += 1
                children.append(child)
        self.population = np.array(children)
        self.generation += 1
        self.last_events = events
        return self.ask()

    def _tournament(self, fit: np.ndarray) -> int:
        i, j = self.rng.integers(len(fit), size=2)
        return int(i if fit[i] >= fit[j] else j)

    def to_dict(self) -> dict:
        """Population, generation and RNG state, for checkpoints."""
        return {"population": self.population.copy(), "generation": self.generation,
                "gene_scale": self.gene_scale.copy(),
                "rng_state": self.rng.bit_generator.state}

    @classmethod
    def from_dict(cls, config: GAConfig, data: dict) -> "RealCodedGA":
        """Inverse of :meth:`to_dict` (the Generator resumes where it stopped)."""
        bit_generator = getattr(np.random, data["rng_state"]["bit_generator"])()
        bit_generator.state = data["rng_state"]
        ga = cls(config, data["gene_scale"], np.random.Generator(bit_generator),
                 data["population"])
        ga.generation = int(data["generation"])
        return ga
