"""Balance quality: the figures every held-out table reports, the push-recovery grid, the
fitness rankings that see tracking, and the same-search linear law (the balance issue)."""

import importlib.util
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from biped_marl.agents.agent_types import (expert_linear_gains, get_agent_type, initial_search,
                                           actor_from_genome)
from biped_marl.agents.asn import FuzzyActionNetwork, expert_genome
from biped_marl.agents.linear_law import local_gains
from biped_marl.workers.evaluation import quality
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.ranking import RANKINGS
from biped_marl.workers.training.robust_options import RobustOptions
from biped_marl.workers.evaluation.controllers import controller_policy
from biped_marl.workers.training.protocols import ranking_key
from biped_marl.workers.training.ranking import MARGIN_CAPPED_LEVELS_M, deciding_shares
from biped_marl.workers.evaluation.seeds import GA, agent_rng

ROOT = Path(__file__).resolve().parent.parent


def _benchmark(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks itself up there
    spec.loader.exec_module(module)
    return module


def _push_recovery():
    return _benchmark("push_recovery")


def test_smoothness_is_the_amplitude_weighted_mean_frequency():
    t = np.arange(600) / 60.0
    assert quality.smoothness_hz(np.sin(2 * np.pi * 2.0 * t), 60) == pytest.approx(2.0, abs=0.3)
    assert quality.smoothness_hz(np.sin(2 * np.pi * 12.0 * t), 60) == pytest.approx(12.0, abs=1)
    assert quality.smoothness_hz(np.full(600, 3.0), 60) == 0.0  # an offset is not rough
    mixed = np.sin(2 * np.pi * 2.0 * t) + 0.5 * np.sin(2 * np.pi * 12.0 * t)
    assert 2.0 < quality.smoothness_hz(mixed, 60) < 12.0
    with pytest.raises(ValueError, match="control_hz"):
        quality.smoothness_hz(t, 0)


def _infos(x: float, y: float, desired: float = 0.0, xi_y: float = math.nan,
           loaded: tuple = (True, True)) -> dict:
    frontal = {"capture_point_m": xi_y, "feet_extent_m": ((0.03, 0.13), (-0.13, -0.03)),
               "feet_in_support": loaded}
    return {"agent_x": {"zmp_m": x, "zmp_desired_m": desired},
            "agent_y": {"zmp_m": y, "zmp_desired_m": desired, **frontal}}


def _single(stance: str, xi_y: float) -> dict:
    """agent_y's infos in single support on the left (+y) or the right foot."""
    left = stance == "left"
    return {"capture_point_m": xi_y, "feet_extent_m": ((0.03, 0.13), (-0.13, -0.03)),
            "feet_in_support": (left, not left)}


def test_the_outer_margin_is_measured_from_the_edge_away_from_the_other_foot():
    # on the left foot the outer edge is its +y edge; the capture point leaving the foot
    # inward (toward the right foot, where the next step lands) is walking, not a loss
    assert quality.outer_margin_m(_single("left", 0.10)) == pytest.approx(0.03)
    assert quality.outer_margin_m(_single("left", 0.15)) == pytest.approx(-0.02)
    assert quality.outer_margin_m(_single("left", -0.05)) == pytest.approx(0.18)
    assert quality.outer_margin_m(_single("right", -0.12)) == pytest.approx(0.01)
    assert quality.outer_margin_m(_single("right", 0.05)) == pytest.approx(0.18)
    both = {**_single("left", 0.10), "feet_in_support": (True, True)}
    assert quality.outer_margin_m(both) == pytest.approx(0.03)
    assert quality.outer_margin_m({**both, "capture_point_m": -0.01}) == pytest.approx(0.12)
    assert math.isnan(quality.outer_margin_m({**both, "feet_in_support": (False, False)}))
    assert math.isnan(quality.outer_margin_m({**both, "capture_point_m": math.nan}))


def test_the_meter_keeps_the_walks_smallest_and_mean_outer_margin():
    meter = quality.QualityMeter(_infos(0.0, 0.0))
    for xi in (0.0, 0.10, math.nan, 0.12):  # margins 0.13, 0.03, none, 0.01
        meter.step(_infos(0.0, 0.0, xi_y=xi), (0.0, 0.0))
    figures = meter.figures(60)
    assert figures["outer_margin_y_min_m"] == pytest.approx(0.01)
    assert figures["outer_margin_y_mean_m"] == pytest.approx((0.13 + 0.03 + 0.01) / 3)
    assert set(quality.MARGIN_COLUMNS) <= set(figures)
    assert not set(quality.MARGIN_COLUMNS) & set(quality.QUALITY_COLUMNS)
    empty = quality.QualityMeter(_infos(0.0, 0.0))
    empty.step(_infos(0.0, 0.0), (0.0, 0.0))  # no capture point: no margin
    assert math.isnan(empty.figures(60)["outer_margin_y_min_m"])


def test_the_meter_counts_chatter_and_error_in_each_plane_apart():
    meter = quality.QualityMeter(_infos(0.0, 0.0))
    for k in range(10):  # x jumps 6 cm every step, y creeps 1 cm
        meter.step(_infos(0.06 * (k % 2), 0.01 * k), (float(k % 2), 0.0))
    figures = meter.figures(60)
    assert figures["chatter_x_share"] == pytest.approx(0.9)  # the first step starts at 0
    assert figures["chatter_y_share"] == 0.0
    assert figures["zmp_rms_x_m"] == pytest.approx(math.sqrt(5 * 0.06 ** 2 / 10))
    assert figures["smoothness_y_hz"] == 0.0 and figures["smoothness_x_hz"] > 20


def test_pooled_weights_each_step_alike_and_marks_missing_figures():
    rows = [{"steps": 100, "chatter_x_share": 0.5, "zmp_rms_x_m": 0.02},
            {"steps": 300, "chatter_x_share": 0.1, "zmp_rms_x_m": 0.04}]
    for r in rows:
        r.update({c: 0.0 for c in quality.QUALITY_COLUMNS if c not in r})
    out = quality.pooled(rows)
    assert out["chatter_x_share"] == pytest.approx(0.2)
    assert out["zmp_rms_x_m"] == pytest.approx(math.sqrt((100 * 4e-4 + 300 * 16e-4) / 400))
    legacy = quality.pooled([{"steps": 10, "chatter_share": 0.3}])
    assert math.isnan(legacy["chatter_y_share"])


def _window(fell: bool, walk: float, value: float, tracking: float):
    agent = SimpleNamespace(mean_value=value, mean_tracking_reward=tracking, fitness=1.0)
    return SimpleNamespace(fell=fell, walk_time_s=walk, agents={"agent_x": agent})


def _quality_window(fell: bool, chatter_x: float, value: float = 0.0, rms_x: float = 0.05):
    agent = SimpleNamespace(mean_value=value, mean_tracking_reward=0.0, fitness=1.0)
    return SimpleNamespace(fell=fell, walk_time_s=3.0 if fell else 8.0, agents={"agent_x": agent},
                           quality={"chatter_x_share": chatter_x, "chatter_y_share": 0.0,
                                    "zmp_rms_x_m": rms_x, "zmp_rms_y_m": 0.0})


def test_ga_linear_searches_two_gains_from_the_experts_local_gains():
    expert = FuzzyActionNetwork.from_genome(expert_genome())
    assert np.allclose(expert_linear_gains(), local_gains(expert))
    agent_type = get_agent_type("ga-linear")
    config = TrainConfig(agent_type="ga-linear")
    ga = initial_search(agent_type, config.ga_config(), agent_rng(0, GA, 0))
    assert ga.population.shape == (config.options.population, 2)
    assert np.array_equal(ga.population[0], expert_linear_gains())
    assert ga.population[1:].std(axis=0).min() > 1.0  # init noise 3 gains' units
    law = actor_from_genome(agent_type.actor, np.array([3.0, 1.0]))
    assert law.act(0.1, -0.2) == pytest.approx(-0.1)


def test_controllers_by_name_and_clear_errors_for_the_rest(tmp_path):
    env = TrainConfig().env_config_dict()
    label, policy = controller_policy("linear:3,0.5", env)
    assert policy["actor_kind"] == "linear"
    assert list(policy["agents"]["agent_y"]["genome"]) == [3.0, 0.5]
    assert controller_policy("expert", env)[1]["actor_kind"] == "fuzzy"
    label, policy = controller_policy(str(ROOT / "tests" / "fixtures" / "tiny-robust"), env)
    assert label == "tiny-robust" and policy["env"] == env
    with pytest.raises(ValueError, match="linear:K1,K2"):
        controller_policy("linear:3", env)
    with pytest.raises(ValueError, match="policy.json"):
        controller_policy(str(tmp_path / "nowhere"), env)


def test_j50_interpolates_from_the_unpushed_baseline():
    from biped_marl.workers.evaluation.pushes import j50
    grid = np.array([0.0, 1.0, 2.0, 3.0])
    assert j50(grid, np.array([1.0, 1.0, 0.75, 0.25])) == pytest.approx(2.5)
    assert j50(grid, np.array([1.0, 1.0, 1.0, 1.0])) == math.inf
    assert j50(grid, np.array([0.25, 0.0, 0.0, 0.0])) == 0.0
    with pytest.raises(ValueError, match="baseline"):
        j50(grid[1:], np.array([1.0, 0.5, 0.0]))


def test_the_capture_point_bound_follows_the_robot():
    bound = _push_recovery().capture_point_bound(0.6)
    omega = math.sqrt(9.81 / 0.6)
    assert bound["x"] == pytest.approx(12.0 * omega * 0.09, rel=1e-3)
    assert bound["y"] == pytest.approx(12.0 * omega * 0.05, rel=1e-3)


def test_push_recovery_figures_are_palette_pngs_that_keep_the_curves(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1], [0, 1], color="#ff0000", lw=4)
    _push_recovery().save_palette_png(fig, tmp_path / "f.png")
    plt.close(fig)
    with Image.open(tmp_path / "f.png") as image:
        assert image.mode == "P" and image.size == (440, 330)  # 4 × 3 in at 110 dpi
        colours = {c for _, c in image.convert("RGB").getcolors(256)}
    assert any(r > 200 and g < 60 and b < 60 for r, g, b in colours)  # the red line is kept


@pytest.mark.slow
@pytest.mark.ray
def test_push_recovery_walks_a_grid_and_draws_it(tmp_path, shared_ray):
    out = _push_recovery().main(["--controller", "linear", "--seeds", "1", "--phases", "1",
                                 "--impulses", "1,6", "--workers", "2",
                                 "--out", str(tmp_path / "pr")])
    rows = {r["direction"]: r for r in out["j50"]}
    assert set(rows) == {"forward", "backward", "left", "right"}
    for r in rows.values():  # the law survives 1 N·s and no law survives 6 N·s in any direction
        assert r["survival_1"] == 1.0 and r["survival_6"] == 0.0
        assert 1.0 <= r["j50_ns"] <= 6.0
    assert (tmp_path / "pr" / "push_recovery.png").stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.ray
def test_preset_walks_compares_controllers_seed_by_seed(tmp_path, shared_ray):
    out = _benchmark("preset_walks").main(
        ["--controller", "linear", "--controller", "linear:0,0", "--disturbances", "none",
         "--seeds", "2", "--max-walk-s", "6", "--workers", "2", "--out", str(tmp_path / "pw")])
    walks = {r["controller"]: r["walks"] for r in out["summary"]}
    assert walks == {"linear": 2, "linear:0,0": 0}  # without feedback the gait falls
    (pair,) = out["mcnemar"]
    assert (pair["only_first"], pair["only_second"]) == (2, 0) and pair["p"] == 0.5
    assert len((tmp_path / "pw" / "preset_walks.csv").read_text().splitlines()) == 5


def test_the_quick_job_says_plainly_where_the_champion_stands():
    from biped_marl.workers.reporting.quick import verdict

    def row(k, low, high, rms_x=0.04, rms_y=0.04):
        return {"successes": k, "wilson_low": low, "wilson_high": high,
                "zmp_rms_x_m": rms_x, "zmp_rms_y_m": rms_y}

    ahead = verdict({"champion": row(15, 0.53, 0.89), "expert": row(4, 0.08, 0.42),
                     "linear": row(19, 0.76, 0.99)})
    assert "clearly more" in ahead[0] and "fewer seeds than the hand-tuned" in ahead[1]
    level = verdict({"champion": row(5, 0.11, 0.47), "expert": row(4, 0.08, 0.42),
                     "linear": row(19, 0.76, 0.99)})
    assert "overlap" in level[0] and "clearly behind" in level[1]
    assert "did not learn" in verdict({"champion": row(2, 0.03, 0.3), "expert": row(4, 0.08,
                                                                                    0.42),
                                       "linear": row(2, 0.03, 0.3)})[0]
    def tracking(rms_x, rms_y):
        return verdict({"champion": row(16, 0.58, 0.92, rms_x, rms_y), "expert": row(2, 0.03, 0.3),
                        "linear": row(16, 0.58, 0.92, 0.037, 0.045)}, start="law")

    from_law = tracking(0.036, 0.045)
    assert "started at the hand-tuned linear law" in from_law[0] and "walks 2" in from_law[0]
    assert "as many seeds" in from_law[1]
    assert from_law[2] == ("It tracks the desired ZMP more closely than the law in the "
                           "sagittal plane.")
    assert "as closely as the law" in tracking(0.0368, 0.0452)[2]  # under the printed 0.1 cm
    assert tracking(0.036, 0.047)[2] == ("It tracks the desired ZMP more closely than the law "
                                         "in the sagittal plane, and less closely in the "
                                         "frontal plane.")


def test_graded_tracking_ranks_tracking_after_smoothness_and_before_the_critic():
    smooth = quality.SMOOTH_CHATTER_SHARE
    close = [_quality_window(False, smooth, value=-3.0, rms_x=0.031)] * 3
    loose = [_quality_window(False, smooth, value=-1.0, rms_x=0.060)] * 3
    loose_alike = [_quality_window(False, smooth, value=-0.5, rms_x=0.058)] * 3
    rough_close = [_quality_window(False, 0.50, rms_x=0.020)] * 3
    faller_close = [_quality_window(False, smooth, rms_x=0.020)] + \
        [_quality_window(True, smooth, rms_x=0.020)] * 2
    cfg = RobustOptions(ranking="graded-tracking")
    k = [ranking_key(cfg, 3, "agent_x", w, 1.0)
         for w in (close, loose, loose_alike, rough_close, faller_close)]
    assert k[0] > k[2] > k[1]  # closer tracking first; within one 0.5 cm step, the critic
    assert k[1][:4] == k[2][:4] and k[0][2] == 3 * 14 and k[1][2] == 3 * 9
    assert k[1] > k[3]  # smoothness still comes before tracking
    assert k[3] > k[4]  # and survival before both


def _margin_window(fell: bool, margin_m: float, chatter_x: float = 0.2, rms_x: float = 0.04,
                   value: float = 0.0):
    window = _quality_window(fell, chatter_x, value=value, rms_x=rms_x)
    window.quality["outer_margin_y_min_m"] = margin_m
    window.agents["agent_y"] = window.agents["agent_x"]
    return window


def test_graded_margin_capped_ranks_the_margin_only_near_the_outer_edges():
    far_rough = [_margin_window(False, 0.048, chatter_x=0.10, rms_x=0.06)] * 3
    inside_tight = [_margin_window(False, 0.031, chatter_x=0.10, rms_x=0.03)] * 3
    near_edge = [_margin_window(False, 0.021, chatter_x=0.10, rms_x=0.03)] * 3
    cfg = RobustOptions(ranking="graded-margin-capped")
    k = [ranking_key(cfg, 3, "agent_x", w, 1.0) for w in (far_rough, inside_tight, near_edge)]
    assert k[0][1] == k[1][1] == 3 * 9  # 3.1 and 4.8 cm both score every level to 3 cm
    assert k[1] > k[0] > k[2]  # above the cap tracking decides; near the edge the margin
    assert k[2][1] == 3 * 7  # 2.1 cm: the levels −1.0 … 2.0 cm
    assert max(MARGIN_CAPPED_LEVELS_M) == quality.MARGIN_CAP_M


def test_the_deciding_shares_count_where_each_pair_of_keys_first_differs():
    keys = [(2, 5, 1.0), (2, 5, 0.0), (1, 9, 9.0), (2, 5, 1.0)]
    shares = deciding_shares(keys, ("survived", "smoothness", "value"))
    # 6 pairs: 3 decided by survival (the faller), 2 by the value, 1 tie (genomes 0 and 3)
    assert shares == pytest.approx({"survived": 3 / 6, "smoothness": 0.0, "value": 2 / 6,
                                    "tie": 1 / 6})
    assert deciding_shares([(1, 2)], ("survived", "value")) == \
        {"survived": 0.0, "value": 0.0, "tie": 0.0}


def test_every_ranking_choice_has_a_key_and_an_unknown_one_is_refused():
    windows = [_margin_window(False, 0.03)] * 2
    for name in RANKINGS:
        key = ranking_key(RobustOptions(ranking=name), 3, "agent_x", windows, 1.0)
        assert isinstance(key, tuple) and all(np.isfinite(key)), name
        assert len(key) == len(RANKINGS[name])
    with pytest.raises(ValueError, match="ranking"):
        RobustOptions(ranking="graded-margin-uncapped")
