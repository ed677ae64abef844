"""The robust protocol's defaults are the paper's system: every GA type searches from its own
type's start (Table 3's rules, or random weights for garl) and returns its champion as found;
the law start is a baseline's option set, and every run recorded before still reads as it
computed."""

import json
from pathlib import Path

import pytest

from biped_marl.workers.cli import parse_train_args
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.defaults import (ADDED_FIELDS, BASE_DEFAULTS, LAW_START_OPTIONS,
                                         current_fields, law_start_options)

BALANCE = Path(__file__).resolve().parent.parent / "results" / "balance"
GAFRL = ("gafrl-a", "gafrl-b", "gafrl-c")


def _saved(folder: Path) -> dict:
    return current_fields(json.loads((folder / "config.json").read_text())["config"])


def _differs(config: TrainConfig, saved: dict) -> dict:
    return {k: (saved.get(k), v) for k, v in config.result_affecting().items()
            if saved.get(k) != v}


@pytest.mark.parametrize("agent", (*GAFRL, "garl", "ga-linear", "cmaes-fuzzy"))
def test_every_robust_type_starts_where_the_paper_starts_and_returns_its_champion(agent):
    config = TrainConfig(agent_type=agent)
    assert {k: getattr(config, k) for k in BASE_DEFAULTS} == BASE_DEFAULTS
    assert (config.start, config.champion_floor, config.champion_shrink) == \
        ("table3", "none", 1.0)
    assert (config.ranking, config.champion) == ("graded-tracking", "smooth")
    assert config.command() == ["gafrl-train", "--agent", agent, "--seed", "0",
                                "--protocol", "robust", "--out", "results/run"]


def test_the_paper_protocol_keeps_its_own_fixed_options():
    config = TrainConfig(agent_type="gafrl-c", protocol="paper")
    assert (config.ranking, config.start, config.fuzzy_surface, config.champion_floor,
            config.champion_shrink) == ("survival", "table3", "free", "none", 1.0)


@pytest.mark.parametrize("seed", (0, 1, 2))
@pytest.mark.parametrize("agent", GAFRL)
def test_the_expert_start_runs_the_default_was_chosen_on_are_the_default(agent, seed):
    """The default was chosen on these runs (docs/experiments/learning-from-the-expert.md):
    each is what ``gafrl-train --agent T --seed S`` trains, recorded before the law-start
    options existed and read as it computed."""
    run = BALANCE / f"tracking-{agent}-seed{seed}"
    default = TrainConfig(agent_type=agent, seed=seed)
    assert _differs(default, _saved(run)) == {}
    assert default.max_sim_seconds == _saved(run)["max_sim_seconds"]


def test_a_run_recorded_before_the_options_reads_as_it_computed():
    run = BALANCE / "tracking-gafrl-c-seed0"
    record = json.loads((run / "config.json").read_text())["config"]
    assert not set(ADDED_FIELDS) & set(record)
    assert {k: current_fields(record)[k] for k in BASE_DEFAULTS} == BASE_DEFAULTS


def test_the_law_start_baseline_is_one_option_list_and_its_runs_read_as_it():
    """``law_start_options()`` is the option set that the run of gafrl-a on run seed 3 was
    trained under as the default of its day; it records every field it computed with."""
    config = parse_train_args(["--agent", "gafrl-a", "--seed", "3", *law_start_options()])[0]
    assert {k: getattr(config, k) for k in LAW_START_OPTIONS} == LAW_START_OPTIONS
    run = BALANCE / "default-gafrl-a-seed3"
    assert _differs(config, _saved(run)) == {}


def test_a_floor_needs_a_quality_champion_rule():
    assert TrainConfig(agent_type="gafrl-b", champion="validated").champion_floor == "none"
    assert TrainConfig(agent_type="gafrl-b", champion_floor="start").champion_floor == "start"
    with pytest.raises(ValueError, match="champion_floor 'start' applies to"):
        TrainConfig(agent_type="gafrl-b", champion="argmax", champion_floor="start")
