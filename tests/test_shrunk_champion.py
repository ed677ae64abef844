"""A champion shrunk toward its search's start is an actor of the run's kind between the two,
and its replay folder is read as a run's (experiments/shrunk_champion.py)."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from biped_marl.agents.agent_types import actor_from_genome, shrunk_toward_start, start_genome
from biped_marl.agents.linear_law import local_gains
from biped_marl.workers.evaluation import artifacts

BALANCE = Path(__file__).resolve().parents[1] / "results" / "balance"
RUN = BALANCE / "law-odd-capped-gafrl-a-seed2"
GRID = [(x1, x2) for x1 in np.linspace(-1, 1, 9) for x2 in np.linspace(-1, 1, 9)]


def surface(kind: str, genome) -> np.ndarray:
    actor = actor_from_genome(kind, genome)
    return np.array([actor.act(x1, x2) for x1, x2 in GRID])


def test_the_ends_are_the_start_and_the_champion_and_the_middle_lies_between(experiment):
    shrunk = experiment("shrunk_champion")
    champion = json.loads((RUN / "policy.json").read_text())
    start = start_genome("fuzzy", "law")
    for agent in ("agent_x", "agent_y"):
        genome = champion["agents"][agent]["genome"]
        ends = [shrunk.shrunk_policy(RUN, f)["agents"][agent]["genome"] for f in (0.0, 1.0)]
        assert np.array_equal(surface("fuzzy-odd", ends[0]), surface("fuzzy-odd", start))
        assert np.array_equal(surface("fuzzy-odd", ends[1]), surface("fuzzy-odd", genome))
        half = shrunk.shrunk_policy(RUN, 0.5)["agents"][agent]["genome"]
        actor = actor_from_genome("fuzzy-odd", half)
        assert actor.act(0.0, 0.0) == 0.0  # still odd
        for group in (half[:5], half[5:10], half[10:]):
            assert np.all(np.diff(group) > 0)  # still sorted
        low, high = sorted([local_gains(actor_from_genome("fuzzy-odd", genome))[0], 3.0])
        assert low < local_gains(actor)[0] < high
    law = shrunk_toward_start("linear", [1.0, 0.0], [3.0, 1.0], 0.25)
    assert np.allclose(law, [2.5, 0.75])


def test_a_fraction_outside_the_unit_interval_and_a_run_without_a_start_are_refused(
        experiment):
    shrunk = experiment("shrunk_champion")
    for bad in (-0.1, 1.5, float("nan"), "half", True):
        with pytest.raises(ValueError, match="fraction must be a number in"):
            shrunk_toward_start("linear", [1.0, 0.0], [3.0, 1.0], bad)
    with pytest.raises(ValueError, match="tracking-garl-seed0: shrinking toward the start"):
        shrunk.shrunk_policy(BALANCE / "tracking-garl-seed0", 0.5)
    with pytest.raises(ValueError, match="already its champion shrunk by 0.25"):
        shrunk.shrunk_policy(BALANCE / "default-gafrl-a-seed3", 0.5)  # the law-start baseline


def test_the_summary_of_the_committed_walks_is_the_committed_summary(experiment, tmp_path):
    """Summarised from the run's own held-out rows and its reference cache, the three rows are
    the run's held_out_summary.csv, byte for byte."""
    shrunk = experiment("shrunk_champion")
    policy = json.loads((RUN / "policy.json").read_text())
    rows = pd.read_csv(RUN / "held_out.csv").to_dict("records")
    artifacts.write_table(tmp_path / "summary.csv", shrunk.summary_rows(RUN, policy, rows))
    assert (tmp_path / "summary.csv").read_text() == (RUN / "held_out_summary.csv").read_text()


def test_the_walks_of_the_ends_are_the_champions_and_the_starts(experiment, tmp_path,
                                                                 shared_ray):
    """Walked again on the first held-out seed, fraction 1 gives the champion's very rows
    and fraction 0 the start pair's (results/balance/start-law-odd-seed2)."""
    shrunk = experiment("shrunk_champion")
    with pytest.raises(SystemExit, match="--seeds must lie in 1..50"):
        shrunk.main([str(RUN), "--out", str(tmp_path / "x"), "--seeds", "0"])
    for fraction, reference in (("1", RUN), ("0", BALANCE / "start-law-odd-seed2")):
        out = tmp_path / f"f{fraction}"
        shrunk.main([str(RUN), "--fraction", fraction, "--seeds", "1", "--workers", "1",
                     "--out", str(out)])
        committed = (reference / "held_out.csv").read_text().splitlines()
        assert (out / "held_out.csv").read_text().splitlines() == committed[:2]
        summary = pd.read_csv(out / "held_out_summary.csv")
        assert list(summary["controller"]) == ["champion", "expert", "linear"]
        assert list(summary["seeds"]) == [1, 1, 1]
    with pytest.raises(SystemExit, match="exists; choose a new folder"):
        shrunk.main([str(RUN), "--out", str(out)])


def test_champion_shrink_is_a_robust_option_of_searched_fuzzy_and_linear_actors():
    from biped_marl.workers.training.config import TrainConfig

    assert TrainConfig(agent_type="ga-linear", champion_shrink=0.25).champion_shrink == 0.25
    for bad in (0.0, 1.5, float("inf"), True):
        with pytest.raises(ValueError, match="champion_shrink must be a number in"):
            TrainConfig(agent_type="gafrl-c", champion_shrink=bad)
    for agent, protocol in (("garl", "robust"), ("gafrl-c", "paper"), ("frl-c", "paper")):
        with pytest.raises(ValueError, match="champion_shrink 0.5 shrinks a champion"):
            TrainConfig(agent_type=agent, protocol=protocol, champion_shrink=0.5)


@pytest.mark.slow
def test_a_run_under_champion_shrink_searches_as_without_and_returns_the_shrunk_pair(
        experiment, tmp_path):
    """The committed tiny run's command with --champion-shrink 0.5: the same generations,
    byte for byte, and the policy that experiments/shrunk_champion.py makes of the committed
    champion."""
    import shlex

    from biped_marl.workers.cli import train_main

    committed = Path(__file__).resolve().parent / "fixtures" / "tiny-robust"
    argv = shlex.split(json.loads((committed / "config.json").read_text())["command"])
    argv[argv.index("--out") + 1] = str(tmp_path / "shrunk")
    train_main([*argv[1:], "--quiet", "--workers", "2", "--champion-shrink", "0.5"])
    out = tmp_path / "shrunk"
    assert (out / "generations.csv").read_bytes() == (committed / "generations.csv").read_bytes()
    returned = json.loads((out / "policy.json").read_text())["agents"]
    expected = experiment("shrunk_champion").shrunk_policy(committed, 0.5)["agents"]
    for agent in ("agent_x", "agent_y"):
        assert np.array_equal(returned[agent]["genome"], expected[agent]["genome"])
    assert json.loads((out / "config.json").read_text())["config"]["champion_shrink"] == 0.5
