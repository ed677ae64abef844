"""The graded-pushes ranking: every genome also walks pushes near the capture-point bound."""

import math
from types import SimpleNamespace

import pandas as pd
import pytest

from biped_marl.workers.training import push_grade as pg
from biped_marl.workers.cli import train_main
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.push_validation import PUSH_BOUND_SHARE, PUSH_WATCH_S, push_walks
from biped_marl.workers.evaluation.pushes import DIRECTIONS_DEG, capture_point_bound, gait_facts
from biped_marl.workers.training.ranking import ranking_key, ranks
from biped_marl.workers.evaluation.seeds import held_out_seeds, scenario_seeds, validation_seeds


def _walks(*fell: bool) -> list:
    return [SimpleNamespace(fell=f) for f in fell]


def test_the_push_grade_is_the_weaker_direction():
    directions = ["forward", "backward", "forward", "backward"]
    assert pg.push_grade(directions, _walks(False, False, False, False)) == 2
    # forward twice, backward never: an offset that buys one side with the other grades 0
    assert pg.push_grade(directions, _walks(False, True, False, True)) == 0
    assert pg.push_grade(directions, _walks(False, False, True, False)) == 1
    with pytest.raises(ValueError, match="2 directions for 3 walks"):
        pg.push_grade(["left", "right"], _walks(False, False, False))


def test_each_agent_is_pushed_in_its_own_plane_near_the_bound():
    bound = capture_point_bound(gait_facts()[1])
    for plane, names in (("x", {"forward", "backward"}), ("y", {"left", "right"})):
        walks = pg.grade_walks(5, 3, plane, "default")
        assert len(walks) == 2 * pg.PUSH_GRADE_PHASES
        assert {w[0] for w in walks} == names
        for name, _, ranges, length_s in walks:
            assert ranges["push_impulse_ns"] == (PUSH_BOUND_SHARE * bound[plane],) * 2
            assert ranges["push_direction_deg"] == (DIRECTIONS_DEG[name],) * 2
            assert length_s == pytest.approx(ranges["push_first_s"][0] + PUSH_WATCH_S)
            assert length_s <= pg.longest_grade_walk_s() + 1e-12
    with pytest.raises(ValueError, match="plane must be"):
        pg.grade_walks(5, 3, "z", "default")


def test_the_push_scenarios_are_the_generations_own():
    times = {g: pg.push_times_s(g) for g in range(4)}
    cycle_s = gait_facts()[0]
    assert times[0] == times[2] and times[1] == times[3]
    assert times[1][0] - times[0][0] == pytest.approx(cycle_s / 4)  # phases move on
    assert times[0][1] - times[0][0] == pytest.approx(cycle_s / 2)  # both feet in support
    seeds = {g: {w[1] for w in pg.grade_walks(5, g, "x", "default")} for g in range(3)}
    assert len(seeds[0]) == pg.PUSH_GRADE_PHASES
    assert seeds[0] == {w[1] for w in pg.grade_walks(5, 0, "y", "default")}  # shared
    assert not seeds[0] & seeds[1] and not seeds[1] & seeds[2]
    others = (set(scenario_seeds(5, 0, 64)) | set(validation_seeds(5, 64))
              | set(held_out_seeds(5, 64)) | {w[1] for w in push_walks(5, "default")})
    assert not seeds[0] & others


def _window(fell: bool, chatter: float, rms_m: float) -> SimpleNamespace:
    quality = {"chatter_x_share": chatter, "zmp_rms_x_m": rms_m}
    return SimpleNamespace(fell=fell, walk_time_s=8.0, quality=quality,
                           agents={"agent_x": SimpleNamespace(mean_value=0.0)})


def test_the_push_grade_ranks_right_after_the_windows_survived():
    cfg = TrainConfig(ranking="graded-pushes")
    smooth = [_window(False, 0.05, 0.02)] * 2
    rough = [_window(False, 0.6, 0.09)] * 2
    fallen = [_window(True, 0.05, 0.02), _window(False, 0.05, 0.02)]
    keys = [ranking_key(cfg, 5, "agent_x", w, 1.0, grade)
            for w, grade in ((smooth, 0), (rough, 2), (fallen, 2), (smooth, 2))]
    fitness = ranks(keys)
    # a rough genome that takes pushes beats a smooth one that does not; falling in a
    # window still ranks below both; among equal grades smoothness decides
    assert fitness[1] > fitness[0] > fitness[2]
    assert fitness[3] > fitness[1]
    plain = TrainConfig(ranking="graded-tracking")
    assert ranking_key(plain, 5, "agent_x", rough, 1.0) < ranking_key(plain, 5, "agent_x",
                                                                     smooth, 1.0)
    with pytest.raises(ValueError, match="needs the genome's push grade"):
        ranking_key(cfg, 5, "agent_x", smooth, 1.0)


def test_the_config_refuses_what_the_push_grade_cannot_walk():
    with pytest.raises(ValueError, match="needs pairing 'coevolution'"):
        TrainConfig(ranking="graded-pushes", pairing="index")
    short = math.floor(pg.longest_grade_walk_s())
    with pytest.raises(ValueError, match="max_walk_time_s must be at least"):
        TrainConfig(ranking="graded-pushes", max_walk_time_s=short)
    with pytest.raises(ValueError, match="ranking must be one of"):
        TrainConfig(ranking="graded-push")


@pytest.mark.slow
@pytest.mark.ray
def test_a_graded_pushes_run_logs_its_grades_and_resumes_to_the_same_bits(tmp_path, experiment,
                                                                          shared_ray):
    tiny = ["--agent", "gafrl-b", "--seed", "6", "--population", "2", "--scenarios", "1",
            "--window-s", "0.4", "--validation-seeds", "1", "--max-walk-time-s", "9.5",
            "--held-out-seeds", "1", "--ranking", "graded-pushes", "--keep-going",
            "--quiet", "--workers", "2"]
    train_main([*tiny, "--max-generations", "2", "--out", str(tmp_path / "whole")])
    resumed = [*tiny, "--out", str(tmp_path / "resumed")]
    train_main([*resumed, "--max-generations", "1"])
    train_main([*resumed, "--max-generations", "2", "--resume"])
    whole = (tmp_path / "whole" / "generations.csv").read_bytes()
    assert (tmp_path / "resumed" / "generations.csv").read_bytes() == whole
    rows = pd.read_csv(tmp_path / "whole" / "generations.csv")
    top = pg.PUSH_GRADE_PHASES
    for plane in ("x", "y"):
        assert rows[f"best_push_grade_{plane}"].between(0, top).all()
        assert rows[f"mean_push_grade_{plane}"].between(0, top).all()
        # no genome falls in a 0.4 s window, so the push grade ranks first
        assert (rows[f"best_survived_{plane}"] == 1).all()
        assert (rows[f"best_push_grade_{plane}"] >= rows[f"mean_push_grade_{plane}"]).all()
    # every genome walked its window and its four pushes, and a candidate its seed
    episodes = rows["episodes_total"].diff().fillna(rows["episodes_total"])
    assert (episodes >= 2 * 2 * (1 + 2 * top) + 1).all()
    # the champion experiment prints the grades by generation
    table = experiment("champion_validation").champion_rows(tmp_path / "whole")
    assert table["best_grade_x"].tolist() == rows["best_push_grade_x"].tolist()
    assert table["mean_grade_y"].tolist() == rows["mean_push_grade_y"].tolist()
