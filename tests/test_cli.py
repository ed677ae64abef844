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


def test_every_train_config_field_has_a_documented_option():
    import dataclasses

    from biped_marl.workers.cli import FLAG_NAMES, _train_parser
    from biped_marl.workers.training.config import TrainConfig, option_name
    actions = {a.dest: a for a in _train_parser()._actions}
    for field in dataclasses.fields(TrainConfig):
        assert field.name in actions, f"no option for TrainConfig.{field.name}"
        assert len(actions[field.name].help or "") > 10, field.name
        expected = FLAG_NAMES.get(field.name, option_name(field.name))
        assert expected in actions[field.name].option_strings
    parsed = _train_parser().parse_args(["--frl-learning-rate", "0.05", "--keep-going",
                                         "--no-common-seeds"])
    assert parsed.frl_learning_rate == 0.05 and parsed.stop_on_success is False
    assert parsed.common_seeds is False
    assert _train_parser().parse_args(["--agent", "garl"]).agent_type == "garl"


def test_robust_keeps_going_after_success_unless_asked_and_paper_stops():
    from biped_marl.workers.cli import _train_parser
    from biped_marl.workers.training.config import TrainConfig

    def config(argv):
        ns = vars(_train_parser().parse_args(argv))
        return TrainConfig(**{k: v for k, v in ns.items()
                              if k not in ("resume", "overwrite", "quiet", "size_for_workers")})

    assert config([]).stop_on_success is False  # robust: the whole budget
    assert config(["--stop-on-success"]).stop_on_success is True
    assert "--stop-on-success" in config(["--stop-on-success"]).command()
    assert "--keep-going" not in config(["--keep-going"]).command()  # robust's default
    paper = ["--agent", "gafrl-b", "--protocol", "paper"]
    assert config(paper).stop_on_success is True  # the paper's protocol
    assert config([*paper, "--keep-going"]).command()[-1] == "--keep-going"
    with pytest.raises(ValueError, match="stop_on_success must be true or false"):
        TrainConfig(stop_on_success="yes")


def test_the_fuzzy_surface_option_is_checked_and_old_runs_read_as_free():
    from biped_marl.workers.training.config import TrainConfig
    from biped_marl.workers.training.run_folder import RunFolder

    from biped_marl.workers.training.defaults import current_fields

    assert TrainConfig(fuzzy_surface="odd", agent_type="cmaes-fuzzy").actor_kind == "fuzzy-odd"
    assert TrainConfig(agent_type="gafrl-a", fuzzy_surface="free").actor_kind == "fuzzy"
    assert TrainConfig(agent_type="gafrl-a").actor_kind == "fuzzy"  # the default: free
    assert TrainConfig(agent_type="cmaes-fuzzy").actor_kind == "fuzzy"
    with pytest.raises(ValueError, match="fuzzy_surface 'odd' is a robust-protocol option"):
        TrainConfig(agent_type="garl", fuzzy_surface="odd")
    with pytest.raises(ValueError, match="fuzzy_surface 'odd' is a robust-protocol option"):
        TrainConfig(agent_type="gafrl-c", protocol="paper", fuzzy_surface="odd")
    with pytest.raises(ValueError, match=r"fuzzy_surface must be one of \['free', 'odd'\]"):
        TrainConfig(fuzzy_surface="even")
    # a run recorded before the option existed is a "free" run, and not an "odd" one
    run = ROOT / "results" / "balance" / "tracking-gafrl-c-seed0"
    saved = json.loads((run / "config.json").read_text())["config"]
    assert "fuzzy_surface" not in saved
    saved = current_fields(saved)
    config = TrainConfig(**{k: v for k, v in saved.items() if k != "out"})
    assert RunFolder(run).finished_config_differs(config.result_affecting()) == []
    odd = TrainConfig(**{**{k: v for k, v in saved.items() if k != "out"},
                         "fuzzy_surface": "odd"})
    assert RunFolder(run).finished_config_differs(odd.result_affecting()) == ["fuzzy_surface"]


def test_the_start_option_is_checked_and_old_runs_read_as_table3():
    from biped_marl.workers.training.config import TrainConfig
    from biped_marl.workers.training.defaults import current_fields
    from biped_marl.workers.training.run_folder import RunFolder

    assert TrainConfig(start="law", fuzzy_surface="odd").start == "law"
    assert TrainConfig(agent_type="ga-linear", start="law").start == "law"
    for bad in ({"agent_type": "garl"}, {"agent_type": "frl-c"}, {"protocol": "paper"}):
        with pytest.raises(ValueError, match="start 'law' is a robust-protocol option"):
            TrainConfig(start="law", **bad)
    with pytest.raises(ValueError, match=r"start must be one of \['table3', 'law', 'law-wide'\]"):
        TrainConfig(start="pd")
    # the option's first name is read under its current one, in records and on the CLI
    assert current_fields({"fuzzy_start": "law"})["start"] == "law"
    from biped_marl.workers.cli import parse_train_args
    assert parse_train_args(["--fuzzy-start", "law"])[0] == parse_train_args(["--start", "law"])[0]
    assert parse_train_args(["--start", "law"])[0].start == "law"
    run = ROOT / "results" / "balance" / "tracking-gafrl-c-seed0"
    saved = {k: v for k, v in json.loads((run / "config.json").read_text())["config"].items()
             if k != "out"}
    assert "start" not in saved
    saved = current_fields(saved)
    assert RunFolder(run).finished_config_differs(TrainConfig(**saved).result_affecting()) == []
    law = TrainConfig(**{**saved, "start": "law"})
    assert RunFolder(run).finished_config_differs(law.result_affecting()) == ["start"]
