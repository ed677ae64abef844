"""The learning-curve report: IQM as rliable computes it, a stratified bootstrap that resamples
the runs of each stratum alike, and the first point within reach of the law."""

import numpy as np
import pandas as pd
import pytest

from biped_marl.workers.reporting import learning_report
from biped_marl.workers.evaluation.statistics import iqm, stratified_bootstrap


@pytest.mark.parametrize("n", (1, 3, 4, 5, 10, 17))
def test_iqm_is_rliables(n):
    metrics = pytest.importorskip("rliable.metrics", reason="pip install '.[test]'")
    values = np.random.default_rng(n).random(n)
    assert iqm(values) == pytest.approx(metrics.aggregate_iqm(values), rel=1e-12)
    assert iqm(values.reshape(-1, 1)) == pytest.approx(metrics.aggregate_iqm(
        values.reshape(-1, 1)), rel=1e-12)


def test_iqm_drops_the_outer_quarters():
    assert iqm([0.0, 1.0, 2.0, 100.0]) == 1.5
    assert iqm([5.0]) == 5.0
    with pytest.raises(ValueError, match="at least one"):
        iqm([])


def test_the_stratified_bootstrap_resamples_each_stratum_at_its_own_size():
    seen = []

    def statistic(x):
        seen.append(len(x))
        return float(np.mean(x))

    rng = np.random.default_rng(0)
    point, low, high = stratified_bootstrap([[0.0, 1.0], [5.0, 5.0, 5.0]], statistic, rng,
                                            reps=200)
    assert set(seen) == {5}
    assert point == pytest.approx(3.2)
    # the second stratum is constant: only the first one's two runs move the mean
    assert low == pytest.approx(3.0) and high == pytest.approx(3.4)
    same = stratified_bootstrap([[0.4, 0.4, 0.4]], iqm, rng, reps=50)
    assert same == pytest.approx((0.4, 0.4, 0.4))
    with pytest.raises(ValueError, match="every stratum"):
        stratified_bootstrap([[1.0], []], iqm, rng)


def _curves(rates: dict, law: float = 0.9) -> pd.DataFrame:
    rows = []
    for agent, per_seed in rates.items():
        for seed, series in enumerate(per_seed):
            for point, rate in zip((0.0, 7000.0, 56000.0), series):
                rows.append({"agent": agent, "seed": seed, "point_s": point,
                             "sim_seconds": point, "rate": rate, "law_rate": law,
                             "expert_rate": 0.2})
    return pd.DataFrame(rows)


def test_sample_efficiency_is_the_first_point_within_five_points_of_the_law():
    curves = _curves({"gafrl-c": [(0.2, 0.85, 0.9)] * 5, "garl": [(0.0, 0.3, 0.5)] * 3})
    rng = np.random.default_rng(1)
    found = {e["agent"]: e for e in learning_report.sample_efficiency(curves, rng)}
    assert found["gafrl-c"]["first_within_law_s"] == 7000.0
    assert (found["gafrl-c"]["low_s"], found["gafrl-c"]["high_s"]) == (7000.0, 7000.0)
    assert found["garl"]["first_within_law_s"] == float("inf")
    rows = learning_report.aggregate(curves, rng)
    end = [r for r in rows if r["agent"] == "gafrl-c" and r["point_s"] == 56000.0][0]
    assert end["iqm"] == pytest.approx(0.9) and end["runs"] == 5
    assert end["law_iqm"] == pytest.approx(0.9) and end["expert_iqm"] == pytest.approx(0.2)
    text = learning_report.markdown(rows, list(found.values()))
    assert "| gafrl-c | 5 | 7,000 |" in text and "not within the budget" in text


def test_a_folder_without_curves_is_named():
    with pytest.raises(ValueError, match="no run folder with a curve.csv"):
        learning_report.load_curves(learning_report.Path("tests"))
