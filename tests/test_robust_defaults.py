"""The robust protocol's defaults for the GAFRL types are the option set that the committed
balance rows measured, and every run recorded before them still reads as it computed."""

import json
from pathlib import Path

import pytest

from biped_marl.workers.config import TrainConfig
from biped_marl.workers.defaults import ADDED_FIELDS, SEARCHED_FUZZY_DEFAULTS, current_fields

BALANCE = Path(__file__).resolve().parent.parent / "results" / "balance"
GAFRL = ("gafrl-a", "gafrl-b", "gafrl-c")


def _saved(folder: Path) -> dict:
    return current_fields(json.loads((folder / "config.json").read_text())["config"])


def _differs(config: TrainConfig, saved: dict) -> dict:
    return {k: (saved.get(k), v) for k, v in config.result_affecting().items()
            if saved.get(k) != v}


@pytest.mark.parametrize("agent", GAFRL)
def test_the_gafrl_types_default_to_the_searched_fuzzy_option_set(agent):
    config = TrainConfig(agent_type=agent)
    assert {k: getattr(config, k) for k in SEARCHED_FUZZY_DEFAULTS} == SEARCHED_FUZZY_DEFAULTS
    assert config.command() == ["gafrl-train", "--agent", agent, "--seed", "0",
                                "--protocol", "robust", "--out", "results/run"]


@pytest.mark.parametrize("agent", ("garl", "ga-linear", "cmaes-fuzzy"))
def test_the_other_robust_types_keep_their_defaults(agent):
    config = TrainConfig(agent_type=agent)
    assert (config.ranking, config.start, config.fuzzy_surface, config.champion_floor,
            config.champion_shrink) == ("graded-tracking", "table3", "free", "none", 1.0)


def test_the_paper_protocol_is_untouched_by_the_gafrl_defaults():
    config = TrainConfig(agent_type="gafrl-c", protocol="paper")
    assert (config.ranking, config.start, config.fuzzy_surface, config.champion_floor,
            config.champion_shrink) == ("survival", "table3", "free", "none", 1.0)


@pytest.mark.parametrize("seed", (0, 1, 2))
@pytest.mark.parametrize("agent", GAFRL)
def test_the_quarter_rows_are_what_the_default_returns(agent, seed):
    """The searched run behind each quarter row differs from the default only in the shrink,
    which the search never sees (tests/test_shrunk_champion.py): the row, a quarter of its
    champion's departure, is the default's champion."""
    searched = BALANCE / f"law-odd-capped-{agent}-seed{seed}"
    quarter = BALANCE / f"quarter-law-odd-capped-{agent}-seed{seed}"
    default = TrainConfig(agent_type=agent, seed=seed)
    assert _differs(default, _saved(searched)) == {"champion_shrink": (1.0, 0.25)}
    assert default.max_sim_seconds == _saved(searched)["max_sim_seconds"]  # and its budget
    replay = json.loads((quarter / "replay.json").read_text())
    assert replay["run"] == searched.name
    assert "'law' by the fraction 0.25" in replay["replayed"]


def test_the_run_trained_on_run_seed_3_is_the_default():
    run = BALANCE / "law-odd-capped-shrunk-gafrl-b-seed3"
    default = TrainConfig(agent_type="gafrl-b", seed=3)
    assert _differs(default, _saved(run)) == {}
    assert default.max_sim_seconds == _saved(run)["max_sim_seconds"]


def test_a_run_recorded_before_the_options_reads_as_it_computed():
    """A folder whose config.json predates the options is a table3/free/none/1 run, not one
    of today's default."""
    run = BALANCE / "tracking-gafrl-c-seed0"
    record = json.loads((run / "config.json").read_text())["config"]
    assert not set(ADDED_FIELDS) & set(record)
    saved = current_fields(record)
    earlier = TrainConfig(agent_type="gafrl-c", seed=0, ranking="graded-tracking",
                          start="table3", fuzzy_surface="free", champion_floor="none",
                          champion_shrink=1.0)
    assert _differs(earlier, saved) == {}
    assert set(_differs(TrainConfig(agent_type="gafrl-c", seed=0), saved)) == \
        set(SEARCHED_FUZZY_DEFAULTS)


@pytest.mark.parametrize("seed", (0, 1, 2))
def test_the_same_search_linear_law_rows_are_ga_linears_default(seed):
    """The ga-linear rows the default's champions are compared with (the README) are what
    ``gafrl-train --agent ga-linear --seed S`` trains: its defaults did not change."""
    run = BALANCE / f"tracking-ga-linear-seed{seed}"
    default = TrainConfig(agent_type="ga-linear", seed=seed)
    assert _differs(default, _saved(run)) == {}
    assert default.max_sim_seconds == _saved(run)["max_sim_seconds"]


def test_the_floor_of_the_default_follows_the_champion_rule():
    """The GAFRL default's floor applies to the quality rules; another rule keeps none, and
    only an explicit floor with such a rule is refused."""
    assert TrainConfig(agent_type="gafrl-b", champion="validated").champion_floor == "none"
    assert TrainConfig(agent_type="gafrl-b", champion="sturdy").champion_floor == "start"
    with pytest.raises(ValueError, match="champion_floor 'start' applies to"):
        TrainConfig(agent_type="gafrl-b", champion="argmax", champion_floor="start")


def test_the_earlier_default_is_one_option_list():
    from biped_marl.workers.cli import parse_train_args
    from biped_marl.workers.config import earlier_gafrl_options

    earlier = parse_train_args(["--agent", "gafrl-c", *earlier_gafrl_options()])[0]
    run = BALANCE / "tracking-gafrl-c-seed0"
    assert _differs(earlier, _saved(run)) == {}
