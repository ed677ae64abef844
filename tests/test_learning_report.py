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


def _selection_run(folder, validation, held_out, generations=(2, 4, 6)):
    """A run folder with a curve (start + three points) and the champion's validation record
    of each generation."""
    folder.mkdir()
    points = [0, 7000, 42000, 56000]
    pd.DataFrame({"point_s": points, "generation": [0, *generations], "sim_seconds": points,
                  "successes": [1, *held_out], "seeds": 20}).to_csv(folder / "curve.csv",
                                                                    index=False)
    rows = range(1, max(generations) + 1)
    record = {g: v for g, v in zip(generations, validation)}
    pd.DataFrame({"generation": list(rows),
                  "validation_successes": [record.get(g, 0) for g in rows],
                  "validation_seeds": 16}).to_csv(folder / "generations.csv", index=False)


def test_champion_selection_pairs_each_curve_point_with_its_validation_record(
        tmp_path, experiment):
    selection = experiment("champion_selection")
    _selection_run(tmp_path / "a-seed0", validation=(8, 12, 14), held_out=(10, 14, 16))
    _selection_run(tmp_path / "b-seed0", validation=(8, 12, 14), held_out=(10, 14, 16))
    _selection_run(tmp_path / "c-seed1", validation=(10, 15, 16), held_out=(12, 18, 17))
    kept = selection.distinct_runs(sorted(tmp_path.iterdir()))
    # b's curve is a's bytes: one run
    assert [k.name for k in kept] == ["a-seed0", "c-seed1"]
    points = pd.concat([selection.curve_points(k) for k in kept])
    assert points["validation_successes"].tolist() == [8, 12, 14, 10, 15, 16]
    assert points["held_out_successes"].tolist() == [10, 14, 16, 12, 18, 17]
    expected = np.corrcoef([8, 12, 14, 10, 15, 16], [10, 14, 16, 12, 18, 17])[0, 1]
    assert selection.correlation(points) == pytest.approx(expected)
    # a ends on more walks than at 42,000 s, c on fewer
    assert selection.end_against(points, 42000.0) == {"fewer": 1, "as many": 0, "more": 1}
    text = selection.report(points, top=13, compare_s=42000.0, runs=len(kept))
    assert "2 distinct runs, 6 curve points" in text
    assert "validation >= 13 (3)" in text
    with pytest.raises(SystemExit, match="no run folder"):
        selection.main([str(tmp_path / "none-*")])
