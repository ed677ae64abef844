"""The demo CLI and the example script, run briefly."""

import json
import runpy
import sys
from pathlib import Path

import pytest

from biped_marl.workers.reporting.demo import main as demo_main

ROOT = Path(__file__).resolve().parent.parent


def test_demo_writes_results(tmp_path):
    demo_main(["--out", str(tmp_path), "--seconds", "3"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["walk_time_s"] == 3.0 and not summary["fell"]
    lines = (tmp_path / "walk.csv").read_text().splitlines()
    assert len(lines) == 1 + 3 * 60 and "zmp_x_m" in lines[0]


def test_linear_feedback_example_runs(monkeypatch):
    monkeypatch.setattr(sys, "argv", ["linear_feedback.py", "--seconds", "3"])
    module = runpy.run_path(str(ROOT / "examples" / "linear_feedback.py"))
    info = module["main"](["--seconds", "3"])
    assert info["walk_time_s"] == 3.0 and not info["fell"]


def test_every_train_config_field_and_recipe_option_has_a_documented_option():
    import dataclasses

    from biped_marl.workers.cli import _train_parser
    from biped_marl.workers.training.config import TrainConfig
    from biped_marl.workers.training.options_cli import option_name
    from biped_marl.workers.training.recipes import all_option_names
    actions = {a.dest: a for a in _train_parser()._actions}
    names = [f.name for f in dataclasses.fields(TrainConfig) if f.name != "overrides"]
    for name in names + list(all_option_names()):
        assert name in actions, f"no option for {name}"
        assert len(actions[name].help or "") > 10, name
        if name != "stop_on_success":
            assert option_name(name) in actions[name].option_strings
    parsed = _train_parser().parse_args(["--keep-going", "--population", "4"])
    assert parsed.stop_on_success is False and parsed.population == 4
    assert _train_parser().parse_args([]).population is None  # not given: the recipe's
    assert _train_parser().parse_args(["--agent", "garl"]).agent_type == "garl"


def test_robust_keeps_going_after_success_unless_asked_and_paper_stops():
    from biped_marl.workers.cli import parse_train_args
    from biped_marl.workers.training.robust_options import RobustOptions

    def config(argv):
        return parse_train_args(argv)[0]

    assert config([]).options.stop_on_success is False  # robust: the whole budget
    assert config(["--stop-on-success"]).options.stop_on_success is True
    assert "--stop-on-success" in config(["--stop-on-success"]).command()
    assert "--keep-going" not in config(["--keep-going"]).command()  # robust's default
    paper = ["--agent", "gafrl-b", "--protocol", "paper"]
    assert config(paper).options.stop_on_success is True  # the paper's protocol
    assert config([*paper, "--keep-going"]).command()[-1] == "--keep-going"
    with pytest.raises(ValueError, match="stop_on_success must be true or false"):
        RobustOptions(stop_on_success="yes")


def test_the_fuzzy_surface_option_is_checked_and_old_runs_read_as_free():
    from biped_marl.workers.training.config import changed, train_config
    from biped_marl.workers.training.records import config_from_record
    from biped_marl.workers.training.run_folder import RunFolder

    assert train_config(fuzzy_surface="odd", agent_type="cmaes-fuzzy").actor_kind == "fuzzy-odd"
    assert train_config(agent_type="gafrl-a").actor_kind == "fuzzy"  # the default: free
    with pytest.raises(ValueError, match="fuzzy_surface 'odd' shapes a fuzzy actor"):
        train_config(agent_type="garl", fuzzy_surface="odd")
    with pytest.raises(ValueError, match="has no option fuzzy_surface"):
        train_config(agent_type="gafrl-c", protocol="paper", fuzzy_surface="odd")
    with pytest.raises(ValueError, match=r"fuzzy_surface must be one of \['free', 'odd'\]"):
        train_config(fuzzy_surface="even")
    # a run recorded before the option existed is a "free" run, and not an "odd" one
    run = ROOT / "results" / "balance" / "tracking-gafrl-c-seed0"
    saved = json.loads((run / "config.json").read_text())["config"]
    assert "fuzzy_surface" not in saved
    config = config_from_record(saved)
    assert RunFolder(run).finished_config_differs(config.result_affecting()) == []
    odd = changed(config, fuzzy_surface="odd")
    assert RunFolder(run).finished_config_differs(odd.result_affecting()) == ["fuzzy_surface"]


def test_the_start_option_is_checked_and_old_runs_read_as_table3():
    from biped_marl.workers.cli import parse_train_args
    from biped_marl.workers.training.config import changed, train_config
    from biped_marl.workers.training.records import config_from_record, flat_fields
    from biped_marl.workers.training.run_folder import RunFolder

    assert train_config(start="law", fuzzy_surface="odd").start == "law"
    assert train_config(agent_type="ga-linear", start="law").start == "law"
    with pytest.raises(ValueError, match="start 'law' applies to the population-searched"):
        train_config(start="law", agent_type="garl")
    with pytest.raises(ValueError, match="has no option start"):
        train_config(start="law", agent_type="frl-c")
    with pytest.raises(ValueError, match=r"start must be one of \['table3', 'law'\]"):
        train_config(start="pd")
    # the option's first name is read under its current one, in records and on the CLI
    assert flat_fields({"fuzzy_start": "law"})["start"] == "law"
    assert parse_train_args(["--fuzzy-start", "law"])[0] == parse_train_args(["--start", "law"])[0]
    run = ROOT / "results" / "balance" / "tracking-gafrl-c-seed0"
    saved = json.loads((run / "config.json").read_text())["config"]
    assert "start" not in saved
    config = config_from_record(saved)
    assert RunFolder(run).finished_config_differs(config.result_affecting()) == []
    law = changed(config, start="law")
    assert RunFolder(run).finished_config_differs(law.result_affecting()) == ["start"]
