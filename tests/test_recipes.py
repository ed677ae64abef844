"""Training recipes: a run is an agent type, a seed and a named, versioned recipe with its
overrides; the default is the paper's system; every committed run folder reads as the
recipe it computed with, and a recorded command means the same thing forever."""

import json
import subprocess
from dataclasses import asdict, fields
from pathlib import Path

import pytest

from biped_marl.workers.cli import parse_train_args
from biped_marl.workers.training.config import TrainConfig, changed, train_config
from biped_marl.workers.training.recipes import RECIPES, closest_recipe, get_recipe
from biped_marl.workers.training.records import (RecordError, config_from_record, flat_fields,
                                                 resolved_fields)

ROOT = Path(__file__).resolve().parent.parent
GAFRL = ("gafrl-a", "gafrl-b", "gafrl-c")


def committed_configs() -> list[Path]:
    files = subprocess.run(["git", "ls-files", "*config.json"], cwd=ROOT, capture_output=True,
                           text=True).stdout.split()
    return [ROOT / f for f in files]


def test_train_config_has_at_most_twenty_fields():
    assert len(fields(TrainConfig)) <= 20


@pytest.mark.parametrize("agent", (*GAFRL, "garl", "ga-linear", "cmaes-fuzzy"))
def test_every_robust_type_starts_where_the_paper_starts_and_returns_its_champion(agent):
    config = TrainConfig(agent_type=agent)
    o = config.options
    assert config.recipe == "robust@1" and config.overrides == {}
    assert (o.start, o.fuzzy_surface, o.champion_floor, o.champion_shrink, o.ranking) == \
        ("table3", "free", "none", 1.0, "graded-tracking")
    assert config.command() == ["gafrl-train", "--agent", agent, "--seed", "0",
                                "--recipe", "robust@1", "--out", "results/run"]


def test_frl_types_take_the_paper_recipe_and_refuse_a_robust_one():
    assert TrainConfig(agent_type="frl-c").recipe == "paper@1"
    with pytest.raises(ValueError, match="accepts only a paper-protocol recipe"):
        TrainConfig(agent_type="frl-c", recipe="robust")


def test_a_recipe_is_named_with_or_without_its_version_and_unknown_ones_are_named():
    assert get_recipe("law-start") is get_recipe("law-start@1")
    with pytest.raises(ValueError, match="recipe must be one of paper@1, robust@1"):
        get_recipe("robust@9")
    assert len({r.key for r in RECIPES}) == len(RECIPES)


def test_an_override_the_recipe_has_no_option_for_is_refused_by_name():
    with pytest.raises(ValueError, match="has no option ranking"):
        TrainConfig(agent_type="gafrl-c", recipe="paper", overrides={"ranking": "x"})
    with pytest.raises(ValueError, match="unknown TrainConfig field or recipe option: pairing"):
        train_config(pairing="index")
    with pytest.raises(ValueError, match="RobustOptions.ranking must be one of"):
        train_config(ranking="smooth")


def test_overrides_equal_to_the_recipe_are_dropped_and_the_command_round_trips():
    config = train_config(agent_type="gafrl-b", seed=3, population=20, window_s=4.0,
                          recipe="law-start", stop_on_success=True)
    assert config.overrides == {"stop_on_success": True, "window_s": 4.0}
    again = parse_train_args(config.command()[1:])[0]
    assert again == config
    assert changed(config, window_s=8.0).overrides == {"stop_on_success": True}


def test_the_law_start_baseline_is_a_recipe_and_its_committed_run_reads_as_it():
    run = ROOT / "results" / "balance" / "default-gafrl-a-seed3"
    config = config_from_record(json.loads((run / "config.json").read_text())["config"])
    assert (config.recipe, config.overrides) == ("law-start@1", {})
    assert asdict(config.options) == asdict(get_recipe("law-start").options)


def test_every_committed_run_reads_as_a_recipe_with_the_values_it_recorded():
    """Each committed config.json, whatever version wrote it, is a recipe plus overrides
    whose resolved options are the values it recorded, field by field."""
    configs = committed_configs()
    assert len(configs) > 40
    for path in configs:
        record = json.loads(path.read_text())["config"]
        config = config_from_record(record)
        flat = flat_fields(record) if "recipe" not in record else config.result_affecting()
        resolved = config.result_affecting()
        assert {k: v for k, v in resolved.items() if k in flat and flat[k] != v} == {}, path
        assert resolved_fields(record) == resolved


def test_a_record_of_a_removed_option_is_refused_naming_it():
    record = {"agent_type": "gafrl-b", "protocol": "robust", "confirmation_seeds": 16}
    with pytest.raises(RecordError, match="confirmation_seeds = 16"):
        config_from_record(record)


def test_an_older_record_is_read_as_the_recipe_it_differs_from_least():
    options = asdict(get_recipe("law-start").options)
    recipe, overrides = closest_recipe("robust", {**options, "champion_shrink": 1.0})
    assert (recipe.key, overrides) == ("law-start@1", {"champion_shrink": 1.0})
    recipe, overrides = closest_recipe("robust", asdict(get_recipe("robust").options))
    assert (recipe.key, overrides) == ("robust@1", {})


def test_options_that_shape_only_some_actors_are_refused_elsewhere():
    with pytest.raises(ValueError, match="fuzzy_surface 'odd' shapes a fuzzy actor"):
        train_config(agent_type="garl", fuzzy_surface="odd")
    with pytest.raises(ValueError, match="start 'law' applies to the population-searched"):
        train_config(agent_type="garl", start="law")
