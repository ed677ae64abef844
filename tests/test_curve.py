"""The learning curve: a point at t simulated seconds is the champion the same run returns with
a budget of t, walked on a prefix of the held-out seeds, and the curve changes no other byte."""

import numpy as np
import pandas as pd
import pytest

from biped_marl.workers.training import curve
from biped_marl.workers.cli import parse_train_args
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.evaluation.seeds import held_out_seeds
from biped_marl.workers.training.trainer import Trainer

TINY = ["--agent", "gafrl-c", "--seed", "5", "--population", "4", "--scenarios", "2",
        "--window-s", "0.5", "--validation-seeds", "2", "--max-walk-time-s", "2",
        "--held-out-seeds", "3", "--keep-going", "--quiet", "--workers", "2"]
"""A tiny robust run: each generation spends about 10 simulated s."""


def test_a_point_is_taken_once_at_the_first_generation_that_reaches_it():
    genomes = {"agent_x": [1.0], "agent_y": [2.0]}
    snaps = curve.snapshot_due([], 0.0, 0, genomes, 50.0, (0.0, 10.0, 20.0, 60.0))
    assert [(s["point_s"], s["generation"]) for s in snaps] == [(0.0, 0)]
    snaps = curve.snapshot_due(snaps, 9.0, 1, genomes, 50.0, (0.0, 10.0, 20.0, 60.0))
    assert len(snaps) == 1  # 10 s not reached yet
    snaps = curve.snapshot_due(snaps, 25.0, 2, {"agent_x": [3.0], "agent_y": [4.0]}, 50.0,
                               (0.0, 10.0, 20.0, 60.0))
    assert [(s["point_s"], s["generation"], s["sim_seconds"]) for s in snaps] == \
        [(0.0, 0, 0.0), (10.0, 2, 25.0), (20.0, 2, 25.0)]
    assert snaps[1]["genomes"] == {"agent_x": [3.0], "agent_y": [4.0]}
    later = curve.snapshot_due(snaps, 90.0, 5, genomes, 50.0, (0.0, 10.0, 20.0, 60.0))
    assert later == snaps  # 60 s is at or past the budget: the end is its own point


def test_known_walks_are_read_and_every_other_pair_walks_once():
    rows = [{"success": True, "steps": 10, "chatter_x_share": 0.1, "chatter_y_share": 0.2,
             "zmp_rms_x_m": 0.03, "zmp_rms_y_m": 0.04, "smoothness_x_hz": 1.0,
             "smoothness_y_hz": 1.0}] * 4
    start, other = {"agent_x": [0.0], "agent_y": [0.0]}, {"agent_x": [1.0], "agent_y": [1.0]}
    snaps = [{"point_s": p, "generation": g, "sim_seconds": p, "genomes": genomes}
             for p, g, genomes in ((0.0, 0, start), (7.0, 1, other), (14.0, 2, other))]
    walked = []

    def walk(genomes):
        walked.append(genomes)
        return rows[:2]

    known = {curve.genome_key("fuzzy", start): rows}
    out = curve.curve_rows(snaps, "fuzzy", walk, known,
                           {"point_s": 20.0, "generation": 3, "sim_seconds": 21.0,
                            "rows": rows}, count=2)
    assert walked == [other]  # the start is known, the other pair walks once
    assert [r["point_s"] for r in out] == [0.0, 7.0, 14.0, 20.0]
    assert [r["seeds"] for r in out] == [2, 2, 2, 2]
    assert out[0]["zmp_rms_x_m"] == pytest.approx(0.03)


def _config(out, budget_s):
    return parse_train_args([*TINY, "--max-sim-seconds", str(budget_s), "--out", str(out)])[0]


@pytest.mark.slow
def test_a_curve_point_is_the_run_with_that_budget_and_changes_no_other_byte(tmp_path):
    full, short = _config(tmp_path / "full", 40.0), _config(tmp_path / "short", 15.0)
    plain = _config(tmp_path / "plain", 40.0)
    with WorkerPool(full.env_config_dict(), workers=2) as pool:  # one pool for the three
        for config, points in ((full, (0.0, 15.0)), (short, ()), (plain, ())):
            Trainer(config, pool, progress=False, curve_points_s=points).run()
    for name in ("generations.csv", "held_out.csv", "summary.json", "policy.json"):
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "plain" / name).read_bytes()
    rows = pd.read_csv(tmp_path / "full" / "curve.csv")
    assert list(rows.columns) == curve.CURVE_COLUMNS
    assert list(rows["point_s"]) == [0.0, 15.0, 40.0]
    gens = pd.read_csv(tmp_path / "full" / "generations.csv")
    first = gens[gens["sim_seconds_total"] >= 15.0].iloc[0]
    assert rows.loc[1, "generation"] == first["generation"]
    assert rows.loc[1, "sim_seconds"] == pytest.approx(first["sim_seconds_total"])
    # the point at 15 s walks what the run with a 15 s budget returns, on the same seeds
    budget = pd.read_csv(tmp_path / "short" / "held_out.csv")
    assert rows.loc[1, "successes"] == budget["success"].head(3).sum()
    short_curve = pd.read_csv(tmp_path / "short" / "curve.csv")
    assert np.allclose(short_curve.iloc[-1][curve.CURVE_COLUMNS[3:]].astype(float),
                       rows.iloc[1][curve.CURVE_COLUMNS[3:]].astype(float))
    # the end is the held-out walks' first seeds; the start is the expert, read off its walks
    held = pd.read_csv(tmp_path / "full" / "held_out.csv")
    assert list(held["seed"]) == held_out_seeds(full.seed, 3)
    assert rows.loc[2, "successes"] == held["success"].sum()
    assert rows.loc[0, "generation"] == 0 and rows.loc[0, "sim_seconds"] == 0.0
    assert full.max_sim_seconds == 40.0 and short.max_sim_seconds == 15.0
    assert list(pd.read_csv(tmp_path / "plain" / "curve.csv")["point_s"]) == \
        [plain.max_sim_seconds]  # no points before the end: the end alone
