"""Population searches by name: the seam through which the training loop asks and tells.

A search is one agent's population search over real genomes. The loop needs four things of it
(:class:`PopulationSearch`): ``ask()`` the population, ``tell(fitness)`` (higher is better),
``to_dict()`` for the checkpoint, and ``population`` (its first row is where the run starts).
Each entry of :data:`SEARCHES` says how to start one for an agent type and how to rebuild it
from its checkpoint; an agent type names its search (``AgentType.search``).

Adding a search algorithm is one file with its class plus one entry here (a test registers a
random search this way and trains it end to end).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from .cmaes import CMAES
from .ga import GAConfig, RealCodedGA


class PopulationSearch(Protocol):
    """What the training loop uses of a search."""

    population: np.ndarray

    def ask(self) -> np.ndarray:
        """The current population (P, genes)."""

    def tell(self, fitness) -> np.ndarray:
        """Breed from ``fitness`` (P,), higher is better; return the next population."""

    def to_dict(self) -> dict:
        """Plain data, for the checkpoint."""


@dataclass(frozen=True)
class SearchStart:
    """Where an agent type's search starts (``agent_types.search_start``)."""

    genome: np.ndarray | None
    """The expert-initialised start genome, or None for random weights."""
    gene_scale: np.ndarray
    """Per-gene scale of the genome."""
    random_range: tuple[float, float] = (0.0, 0.0)
    """Uniform range of random start genomes (when ``genome`` is None)."""


@dataclass(frozen=True)
class Search:
    """One registered search algorithm."""

    start: Callable[[SearchStart, GAConfig, np.random.Generator], PopulationSearch]
    """A fresh search: the start, the population options, the agent's Generator."""
    restore: Callable[[GAConfig, dict], PopulationSearch]
    """The search rebuilt from its ``to_dict()``."""


def _ga_start(start: SearchStart, config: GAConfig, rng: np.random.Generator) -> RealCodedGA:
    if start.genome is not None:
        return RealCodedGA.around_expert(config, start.genome, start.gene_scale, rng)
    low, high = start.random_range
    return RealCodedGA.random(config, start.gene_scale.size, low, high, start.gene_scale, rng)


def _cmaes_start(start: SearchStart, config: GAConfig, rng: np.random.Generator) -> CMAES:
    if start.genome is None:
        raise ValueError("the CMA-ES search needs an expert-initialised actor (a start genome)")
    return CMAES(start.genome, config.init_noise, start.gene_scale, config.population, rng)


SEARCHES: dict[str, Search] = {
    "ga": Search(start=_ga_start, restore=RealCodedGA.from_dict),
    "cmaes": Search(start=_cmaes_start, restore=lambda config, data: CMAES.from_dict(data)),
}
"""The population searches by name (``AgentType.search``)."""


def get_search(name: str) -> Search:
    """The search called ``name``; ValueError naming the choices otherwise."""
    if name not in SEARCHES:
        raise ValueError(f"unknown search {name!r}; expected one of {sorted(SEARCHES)}")
    return SEARCHES[name]
