"""The paper's agent types (Tables 1, 2 and 5) as named configs, and their factories.

| name | actor | critic | feedback | learning |
|---|---|---|---|---|
| ``garl`` | 3-layer NN, random | 3-layer NN | crisp | GA + TD |
| ``gafrl-a`` | fuzzy, Table 3 | 3-layer NN | crisp | GA + TD |
| ``gafrl-b`` | fuzzy, Table 3 | fuzzy, Table 4 | crisp | GA + TD |
| ``gafrl-c`` | fuzzy, Table 3 | fuzzy, Table 4 | fuzzy | GA + TD |
| ``frl-nn``, ``frl-a``, ``frl-b``, ``frl-c`` | as the four above | as above | as above | gradient actor-critic |
| ``cmaes-fuzzy`` | fuzzy, Table 3 | fuzzy, Table 4 | fuzzy | CMA-ES + TD (baseline) |
| ``ga-linear`` | linear law (k1, k2), from the expert's local gains | fuzzy, Table 4 | fuzzy | GA + TD (baseline) |

``cmaes-fuzzy`` is robust gafrl-c with the GA replaced by a CMA-ES per agent (``cmaes.py``);
``ga-linear`` is robust gafrl-c with the fuzzy network replaced by the two-gain law
θ = −(k1·Δzmp + k2·Δżmp): the same search, fitness, budget and seeds, so that what the fuzzy
nonlinearity buys over the best linear law the search finds is measured, not assumed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import asn, nn_actor
from .asn import FuzzyActionNetwork, OddFuzzyActionNetwork
from .linear_law import REFERENCE_GAINS, LinearLaw, local_gains
from .mlp_actor import MlpActor
from .paper import SWING_LIMIT_DEG
from .critics import AHCCritic, FuzzyCritic
from .ga import GAConfig
from .search import PopulationSearch, SearchStart, get_search
from .nn_actor import NeuralActor


@dataclass(frozen=True)
class AgentType:
    """What one agent type is made of."""

    name: str
    """Its name, as on the CLI."""
    actor: str
    """"nn" (3-layer network), "fuzzy" (5-layer ASN) or "linear" (two gains)."""
    critic: str
    """"nn" (AHC, Eqs. 3–6) or "fuzzy" (Table 4)."""
    feedback: str
    """"crisp" (Eq. 12) or "fuzzy" (Table 4)."""
    learning: str
    """"ga" (GA + TD) or "frl" (gradient actor-critic, online)."""
    paper_case: str
    """Table 5's case, or the Fig. 12 baseline it mirrors."""
    search: str = "ga"
    """Population search of "ga" learning, a name in ``search.SEARCHES``: "ga" (the
    real-coded GA) or "cmaes"."""


AGENT_TYPES: dict[str, AgentType] = {t.name: t for t in (
    AgentType("garl", "nn", "nn", "crisp", "ga", "I"),
    AgentType("gafrl-a", "fuzzy", "nn", "crisp", "ga", "II"),
    AgentType("gafrl-b", "fuzzy", "fuzzy", "crisp", "ga", "III"),
    AgentType("gafrl-c", "fuzzy", "fuzzy", "fuzzy", "ga", "IV"),
    AgentType("frl-nn", "nn", "nn", "crisp", "frl", "I (FRL)"),
    AgentType("frl-a", "fuzzy", "nn", "crisp", "frl", "II (FRL)"),
    AgentType("frl-b", "fuzzy", "fuzzy", "crisp", "frl", "III (FRL)"),
    AgentType("frl-c", "fuzzy", "fuzzy", "fuzzy", "frl", "IV (FRL)"),
    AgentType("cmaes-fuzzy", "fuzzy", "fuzzy", "fuzzy", "ga", "IV (CMA-ES)", search="cmaes"),
    AgentType("ga-linear", "linear", "fuzzy", "fuzzy", "ga", "IV (linear law)"),
)}
"""Every agent type by name."""
GA_TYPES = ("garl", "gafrl-a", "gafrl-b", "gafrl-c")
"""The paper's GA types (Table 5, cases I–IV), in its order."""
FRL_TYPES = tuple(t.name for t in AGENT_TYPES.values() if t.learning == "frl")
"""The FRL baselines of the same four cases."""


def get_agent_type(name: str) -> AgentType:
    """The agent type called ``name``; ValueError naming the choices otherwise."""
    if name not in AGENT_TYPES:
        raise ValueError(f"unknown agent type {name!r}; expected one of {sorted(AGENT_TYPES)}")
    return AGENT_TYPES[name]


ACTORS = {"fuzzy": FuzzyActionNetwork, "fuzzy-odd": OddFuzzyActionNetwork, "nn": NeuralActor,
          "linear": LinearLaw, "mlp": MlpActor}
"""The actor kinds by name: each class decodes a genome (``from_genome``). A new actor is one
module with its class plus one entry here."""
SURFACES = {"free": {}, "odd": {"fuzzy": "fuzzy-odd"}}
"""Fuzzy control surfaces by name: the actor kind each replaces. "free" is the paper's (each
group of centres placed freely); "odd" mirrors the centres about zero (θ(0, 0) = 0)."""


def actor_kind(agent_type: AgentType, surface: str = "free") -> str:
    """The actor kind that an agent type's genomes decode into under a fuzzy ``surface``."""
    if surface not in SURFACES:
        raise ValueError(f"unknown fuzzy surface {surface!r}; expected one of {sorted(SURFACES)}")
    return SURFACES[surface].get(agent_type.actor, agent_type.actor)


def actor_from_genome(kind: str, genome):
    """Decode a genome into a policy of the given actor kind."""
    if kind not in ACTORS:
        raise ValueError(f"unknown actor kind {kind!r}; expected one of {sorted(ACTORS)}")
    return ACTORS[kind].from_genome(genome)


def actor_from_dict(data: dict):
    """Rebuild a policy from its ``to_dict()``."""
    return actor_from_genome(data["kind"], data["genome"])


def expert_linear_gains() -> np.ndarray:
    """The expert's (Table 3's) local gains at the origin, (k1, k2) in degrees per
    normalised unit: where a linear-law search starts, as the fuzzy searches start at
    Table 3."""
    return np.array(local_gains(FuzzyActionNetwork.from_genome(asn.expert_genome())))


STARTS = {"table3": {"fuzzy": asn.expert_genome, "linear": expert_linear_gains},
          "law": {"fuzzy": lambda: asn.gain_matched_genome(*REFERENCE_GAINS),
                  "linear": lambda: np.array(REFERENCE_GAINS, dtype=float)},
          "law-wide": {"fuzzy": lambda: asn.gain_matched_genome(*REFERENCE_GAINS,
                                                                reach_deg=SWING_LIMIT_DEG),
                       "linear": lambda: np.array(REFERENCE_GAINS, dtype=float)}}
"""Where an expert-initialised actor's search may start, by name, then actor: "table3" is the
paper's (§5.1: Table 3's MFs, local gains 6.6 °/unit; a linear law starts at those gains);
"law" is the reference linear law (3, 1): Table 3's rules with the input MFs stretched so
that the surface is that law on the inner cells (``asn.gain_matched_genome``), or the two
gains themselves; "law-wide" is that law out to the ±10° swing limit: output centres 5°
apart, so that the surface reaches the limit along each input alone where "law"'s stops at
6.6° (a linear law starts at the two gains under both). NN actors start at random weights
under any."""


def start_genome(actor: str, start: str = "table3") -> np.ndarray:
    """The start genome of a fuzzy or linear actor's search (``STARTS``)."""
    if start not in STARTS:
        raise ValueError(f"unknown search start {start!r}; expected one of {sorted(STARTS)}")
    if actor not in STARTS[start]:
        raise ValueError(f"search start {start!r} has no genome for the {actor!r} actor; "
                         f"expected one of {sorted(STARTS[start])}")
    return STARTS[start][actor]()


def shrunk_toward_start(kind: str, champion, start, fraction: float) -> np.ndarray:
    """An actor of ``kind`` between its search's ``start`` genome (``fraction`` 0) and the
    ``champion`` (1): each genome decoded (an ASN's centres sorted, and mirrored under the
    odd surface; a linear law's two gains), then (1 − f)·start + f·champion, exact at both
    ends. Sorted groups stay sorted and mirrored ones mirrored, so it decodes as written.
    ValueError for a fraction outside [0, 1]."""
    if isinstance(fraction, bool) or not (isinstance(fraction, (int, float))
                                          and np.isfinite(fraction) and 0 <= fraction <= 1):
        raise ValueError(f"fraction must be a number in [0, 1] (0: the start, 1: the "
                         f"champion), got {fraction!r}")
    c = actor_from_genome(kind, champion).genome()
    s = actor_from_genome(kind, start).genome()
    return (1.0 - fraction) * s + fraction * c


def initial_actor(agent_type: AgentType, rng: np.random.Generator):
    """The starting policy: Table 3 for fuzzy actors, its local gains for linear laws,
    random weights for NN actors."""
    if agent_type.actor == "fuzzy":
        return FuzzyActionNetwork.from_genome(asn.expert_genome())
    if agent_type.actor == "linear":
        return LinearLaw.from_genome(expert_linear_gains())
    return NeuralActor.random(rng)


def initial_critic(agent_type: AgentType, rng: np.random.Generator):
    """The starting critic: AHC with U[−0.1, 0.1] weights, or Table 4 on the feedback's scale."""
    if agent_type.critic == "fuzzy":
        return FuzzyCritic.from_table4(agent_type.feedback)
    return AHCCritic.random(rng)


def search_start(agent_type: AgentType, start: str = "table3") -> SearchStart:
    """Where the agent type's population search starts: ``STARTS[start]`` (Table 3 or the
    law (3, 1), as a fuzzy surface or as two gains), or NN weights uniform in ±INIT_RANGE."""
    if agent_type.actor == "fuzzy":
        return SearchStart(start_genome("fuzzy", start), asn.GENE_SCALE)
    if agent_type.actor == "linear":
        return SearchStart(start_genome("linear", start), LinearLaw.GENE_SCALE)
    return SearchStart(None, nn_actor.GENE_SCALE,
                       (-nn_actor.INIT_RANGE, nn_actor.INIT_RANGE))


def initial_search(agent_type: AgentType, config: GAConfig, rng: np.random.Generator,
                   start: str = "table3") -> PopulationSearch:
    """A fresh population search of the agent type's kind (``search.SEARCHES``): the GA
    starts at the expert (``STARTS[start]``) plus perturbations (``init_noise`` gene scales)
    or at random NN weights; CMA-ES is a normal distribution around the expert with σ0 =
    ``init_noise``."""
    return get_search(agent_type.search).start(search_start(agent_type, start), config, rng)


def search_from_dict(agent_type: AgentType, config: GAConfig, data: dict
                     ) -> PopulationSearch:
    """Rebuild an agent's population search from its checkpointed ``to_dict()``."""
    return get_search(agent_type.search).restore(config, data)
