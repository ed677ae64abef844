"""A search algorithm is one class plus one registry entry: a random search, registered here,
trains end to end through the public CLI; the registries refuse unknown names clearly."""

import json

import numpy as np
import pytest

from biped_marl.agents import agent_types, search
from biped_marl.workers.cli import train_main
from biped_marl.workers.training.protocols import PROTOCOLS, get_protocol
from biped_marl.workers.training.recipes import OPTIONS, RECIPES


class RandomSearch:
    """Pure random search: each generation samples around the best genome so far."""

    def __init__(self, centre, spread, population, rng, best=None, best_fitness=-np.inf):
        self.centre, self.spread, self.rng = np.asarray(centre, float), spread, rng
        self.best = self.centre if best is None else np.asarray(best, float)
        self.best_fitness = best_fitness
        self.population = self._sample(population)

    def _sample(self, population):
        pop = self.best + self.rng.normal(0, self.spread, (population, self.best.size))
        pop[0] = self.best
        return pop

    def ask(self):
        return self.population.copy()

    def tell(self, fitness):
        k = int(np.argmax(fitness))
        if fitness[k] > self.best_fitness:
            self.best, self.best_fitness = self.population[k], float(fitness[k])
        self.population = self._sample(len(self.population))
        return self.ask()

    def to_dict(self):
        return {"centre": self.centre.tolist(), "spread": self.spread,
                "population": self.population.tolist(), "best": self.best.tolist(),
                "best_fitness": self.best_fitness,
                "rng": self.rng.bit_generator.state}


def _start(start, config, rng):
    return RandomSearch(start.genome, config.init_noise * start.gene_scale, config.population,
                        rng)


def _restore(config, data):
    rng = np.random.default_rng()
    rng.bit_generator.state = data["rng"]
    out = RandomSearch(data["centre"], data["spread"], 1, rng, data["best"],
                       data["best_fitness"])
    out.population = np.asarray(data["population"])
    return out


@pytest.fixture
def random_search(monkeypatch):
    monkeypatch.setitem(search.SEARCHES, "random", search.Search(_start, _restore))
    monkeypatch.setitem(agent_types.AGENT_TYPES, "random-fuzzy", agent_types.AgentType(
        "random-fuzzy", "fuzzy", "fuzzy", "fuzzy", "ga", "IV (random search)", search="random"))


@pytest.mark.slow
@pytest.mark.ray
def test_a_registered_random_search_trains_end_to_end(random_search, tmp_path):
    out = tmp_path / "run"
    summary = train_main(["--agent", "random-fuzzy", "--seed", "1", "--population", "4",
                          "--window-s", "0.5", "--scenarios", "1", "--validation-seeds", "1",
                          "--max-walk-time-s", "2", "--held-out-seeds", "1",
                          "--max-generations", "2", "--keep-going", "--workers", "2",
                          "--quiet", "--out", str(out)])
    assert summary["agent"] == "random-fuzzy" and summary["iterations"] == 2
    saved = json.loads((out / "checkpoint.json").read_text())["state"]["ga"]["agent_x"]
    assert set(saved) >= {"best", "best_fitness", "population"}  # the search's own state
    resumed = train_main(["--agent", "random-fuzzy", "--seed", "1", "--population", "4",
                          "--window-s", "0.5", "--scenarios", "1", "--validation-seeds", "1",
                          "--max-walk-time-s", "2", "--held-out-seeds", "1",
                          "--max-generations", "3", "--keep-going", "--workers", "2",
                          "--quiet", "--out", str(out), "--resume"])
    assert resumed["iterations"] == 3


def test_unknown_names_are_refused_naming_the_choices():
    with pytest.raises(ValueError, match="expected one of"):
        search.get_search("annealing")
    with pytest.raises(ValueError, match="expected one of"):
        get_protocol("tournament")
    assert set(PROTOCOLS) == set(OPTIONS)  # every protocol has its options
    assert {r.protocol for r in RECIPES} == set(PROTOCOLS)  # and a recipe


def test_the_registries_name_every_kind_and_refuse_an_unknown_one():
    from biped_marl.agents.agent_types import ACTORS, AGENT_TYPES, actor_from_genome
    from biped_marl.workers.training.protocols import PROTOCOLS, get_protocol

    assert {t.actor for t in AGENT_TYPES.values()} <= set(ACTORS)
    for name in PROTOCOLS:
        protocol = get_protocol(name)
        assert protocol.name == name and callable(protocol.generation)
    with pytest.raises(ValueError, match="unknown actor kind 'spline'"):
        actor_from_genome("spline", [0.0])
