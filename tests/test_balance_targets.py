"""What the pooled targets read of a run folder: its J50 table, the paired J50 difference."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from biped_marl.workers.reporting.balance_targets import PUSH_DIRECTIONS, read_j50

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "tests" / "fixtures" / "tiny-robust"


def write_j50(folder: Path, values: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([{"controller": folder.name, "direction": d, "j50_ns": v}
                  for d, v in values.items()]).to_csv(folder / "push_recovery_j50.csv",
                                                      index=False)
    return folder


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
