"""The balance-quality targets are judged from a run folder's logged figures, as specified."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from biped_marl.workers.reporting.balance_targets import (PUSH_DIRECTIONS, Targets, pooled_walks,
                                                read_j50, score_run, score_runs)
from biped_marl.workers.evaluation.seeds import held_out_seeds

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "tiny-robust"


@pytest.fixture
def run(tmp_path) -> Path:
    """A writable copy of the committed tiny robust run."""
    return Path(shutil.copytree(FIXTURE, tmp_path / "tiny-robust"))


def write_j50(folder: Path, values: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([{"controller": folder.name, "direction": d, "j50_ns": v}
                  for d, v in values.items()]).to_csv(folder / "push_recovery_j50.csv",
                                                      index=False)
    return folder


def test_the_figures_are_the_logged_ones_and_unmeasured_pushes_are_not_judged(run):
    summary = pd.read_csv(run / "held_out_summary.csv").set_index("controller")
    row = score_run(run, None, None)
    assert row["walks"] == summary.loc["champion", "successes"]
    assert row["law_walks"] == summary.loc["linear", "successes"]
    assert row["chatter_x"] == pytest.approx(summary.loc["champion", "chatter_x_share"])
    assert row["law_rms_y_m"] == pytest.approx(summary.loc["linear", "zmp_rms_y_m"])
    # the tiny champion chatters (0.69) and tracks worse than the law: both targets missed
    assert row["walks_ok"] and not row["chatter_ok"] and not row["rms_ok"]
    assert row["j50_ok"] is None and row["all_ok"] is None


def test_chatter_and_tracking_are_met_at_their_bounds(run):
    summary = pd.read_csv(run / "held_out_summary.csv").set_index("controller")
    for plane in "xy":
        summary.loc["champion", f"chatter_{plane}_share"] = Targets().chatter_ceiling
        summary.loc["champion", f"zmp_rms_{plane}_m"] = summary.loc["linear",
                                                                    f"zmp_rms_{plane}_m"]
    summary.reset_index().to_csv(run / "held_out_summary.csv", index=False)
    row = score_run(run, None, None)
    assert row["chatter_ok"] and row["rms_ok"]
    summary.loc["champion", "zmp_rms_y_m"] += 1e-4
    summary.reset_index().to_csv(run / "held_out_summary.csv", index=False)
    assert not score_run(run, None, None)["rms_ok"]


def test_j50_may_lie_the_tolerance_below_the_law_in_every_direction(tmp_path, run):
    law = {"forward": 4.0, "backward": 4.5, "left": 3.5, "right": 2.0}
    tolerance = Targets().j50_tolerance_ns
    at_bound = {d: v - tolerance for d, v in law.items()}
    assert score_run(run, at_bound, law)["j50_ok"]
    short = {**at_bound, "backward": law["backward"] - tolerance - 0.05}
    assert not score_run(run, short, law)["j50_ok"]
    write_j50(tmp_path / "push" / run.name, short)
    rows, _ = score_runs([run], tmp_path / "push", write_j50(tmp_path / "law", law))
    assert rows[0]["j50_backward_ns"] == pytest.approx(short["backward"])
    assert rows[0]["j50_ok"] is False and rows[0]["all_ok"] is False


def test_walks_are_worse_only_when_mcnemar_says_so(run):
    record = json.loads((run / "config.json").read_text())
    record["config"]["held_out_seeds"] = 8
    (run / "config.json").write_text(json.dumps(record))
    seeds = held_out_seeds(record["config"]["seed"], 8)
    for path in run.glob("reference_linear_*.csv"):
        path.unlink()
    pd.DataFrame({"seed": seeds, "success": [True] * 8}).to_csv(
        run / "reference_linear_synthetic.csv", index=False)
    pd.DataFrame({"seed": seeds, "success": [False] * 8}).to_csv(run / "held_out.csv",
                                                                 index=False)
    row = score_run(run, None, None)
    assert (row["only_champion"], row["only_law"]) == (0, 8)
    assert row["mcnemar_p"] < 0.05 and not row["walks_ok"]
    pd.DataFrame({"seed": seeds, "success": [False, False] + [True] * 6}).to_csv(
        run / "held_out.csv", index=False)
    assert score_run(run, None, None)["walks_ok"]  # 0 / 2 discordant: p = 0.5


def test_a_run_without_the_laws_walks_on_its_seeds_is_named(run):
    for path in run.glob("reference_linear_*.csv"):
        path.unlink()
    with pytest.raises(ValueError, match="tiny-robust.*linear-law walks"):
        score_run(run, None, None)


def test_the_pooled_walks_allow_the_slack_and_no_more():
    slack = Targets().pooled_walks_slack
    rows = [{"walks": 10, "law_walks": 10}, {"walks": 10 - slack, "law_walks": 10}]
    assert pooled_walks(rows)["pooled_ok"]
    rows[1]["walks"] -= 1
    assert not pooled_walks(rows)["pooled_ok"]


def test_a_j50_table_missing_a_direction_is_named(tmp_path):
    folder = write_j50(tmp_path / "grid", {d: 1.0 for d in PUSH_DIRECTIONS[:3]})
    with pytest.raises(ValueError, match="missing \\['right'\\]"):
        read_j50(folder)
    assert read_j50(tmp_path / "not-run") is None


REPO = Path(__file__).resolve().parents[1]
BALANCE = REPO / "results" / "balance"


def test_the_bootstrap_interval_holds_the_mean_and_refuses_what_it_cannot_average():
    from biped_marl.workers.evaluation.statistics import bootstrap_mean_interval

    values = np.arange(20.0)
    mean, low, high = bootstrap_mean_interval(values, np.random.default_rng(0))
    assert mean == pytest.approx(9.5) and low < mean < high
    assert high - low < 8.0  # the mean's spread, far narrower than the values'
    assert bootstrap_mean_interval([2.0] * 5, np.random.default_rng(0)) == (2.0, 2.0, 2.0)
    for bad in ([], [1.0, float("nan")]):
        with pytest.raises(ValueError, match="finite values"):
            bootstrap_mean_interval(bad, np.random.default_rng(0))


def test_the_paired_j50_difference_resamples_the_same_scenarios_for_both(tmp_path):
    from biped_marl.workers.reporting.balance_targets import censored_interval, paired_j50_difference

    law = pd.read_csv(BALANCE / "push" / "linear" / "push_recovery.csv")
    same, weaker = tmp_path / "same", tmp_path / "weaker"
    for folder in (same, weaker):
        folder.mkdir()
    law.to_csv(same / "push_recovery.csv", index=False)
    falls = (law["direction"] == "forward") & (law["impulse_ns"] >= 3.5)
    law.assign(survived=law["survived"] & ~falls).to_csv(weaker / "push_recovery.csv",
                                                         index=False)
    alike = paired_j50_difference(same, BALANCE / "push" / "linear")
    assert alike == {d: (0.0, 0.0, 0.0) for d in PUSH_DIRECTIONS}
    diff = paired_j50_difference(same, weaker)
    mean, low, high = diff["forward"]
    assert mean > 0 and 0 < low <= mean <= high  # every resample sees the same lost pushes
    assert all(diff[d] == (0.0, 0.0, 0.0) for d in PUSH_DIRECTIONS[1:])
    assert paired_j50_difference(same, tmp_path / "not-run") is None
    fewer = tmp_path / "fewer"
    fewer.mkdir()
    law[law["phase"] > 0].to_csv(fewer / "push_recovery.csv", index=False)
    with pytest.raises(ValueError, match="different scenarios or impulses"):
        paired_j50_difference(same, fewer)
    # off the grid: only the tail that reaches it is unbounded
    values = np.r_[np.linspace(-1.0, 1.0, 99), np.inf]
    low, high = censored_interval(values)
    assert low == pytest.approx(np.percentile(values[:-1], 2.5), abs=0.03) and high < np.inf
    assert censored_interval(np.r_[np.zeros(10), np.inf * np.ones(10)])[1] == np.inf
    assert censored_interval(np.r_[np.zeros(10), np.full(10, np.nan)]) == (-np.inf, np.inf)
