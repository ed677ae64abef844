"""The sturdy champion rule: candidates also take pushes near the capture-point bound."""

import json
import math

import pandas as pd
import pytest

from biped_marl.workers.training import push_validation as pv
from biped_marl.workers.cli import train_main
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.evaluation.pushes import DIRECTIONS_DEG, capture_point_bound, gait_facts
from biped_marl.workers.evaluation.seeds import held_out_seeds, validation_seeds
from biped_marl.workers.training.validation import (ValidationWalk, select_champion, sturdy_candidates,
                                           successes_of)

def _record(survived: dict) -> list:
    """A push record with ``survived[name]`` of ``n`` pushes survived per direction."""
    out = []
    for d, name in enumerate(pv.DIRECTION_ORDER):
        ok, n = survived[name]
        out += [[d, k < ok] for k in range(n)]
    return out


def test_the_push_score_counts_the_weaker_direction_of_each_plane():
    centred = _record({"forward": (8, 12), "backward": (8, 12), "left": (10, 12),
                       "right": (6, 12)})
    offset = _record({"forward": (12, 12), "backward": (4, 12), "left": (10, 12),
                      "right": (6, 12)})
    assert pv.push_score(centred) == 8 + 6
    # the same 16 sagittal survivals, bought one-sidedly: the score sees the offset
    assert pv.push_score(offset) == 4 + 6
    assert pv.direction_survivals(offset) == {"forward": 12, "backward": 4, "left": 10,
                                              "right": 6}


def test_the_push_walks_are_near_the_bound_in_all_four_directions():
    walks = pv.push_walks(3, "default")
    per_direction = pv.PUSH_VALIDATION_SEEDS * pv.PUSH_PHASES
    assert len(walks) == 4 * per_direction
    cycle_s, com_height_m = gait_facts()
    bound = capture_point_bound(com_height_m)
    for d, seed, ranges, length_s in walks:
        name = pv.DIRECTION_ORDER[d]
        impulse = ranges["push_impulse_ns"][0]
        plane = "x" if name in ("forward", "backward") else "y"
        assert impulse == pytest.approx(pv.PUSH_BOUND_SHARE * bound[plane])
        assert ranges["push_direction_deg"] == (DIRECTIONS_DEG[name],) * 2
        at_s = ranges["push_first_s"][0]
        assert pv.PUSH_AT_S <= at_s < pv.PUSH_AT_S + cycle_s
        assert length_s == pytest.approx(at_s + pv.PUSH_WATCH_S)
        assert length_s <= pv.longest_push_walk_s() + 1e-12
    assert [w[0] for w in walks].count(1) == per_direction
    seeds = {w[1] for w in walks}
    assert len(seeds) == pv.PUSH_VALIDATION_SEEDS
    assert not seeds & set(validation_seeds(3, 64)) and not seeds & set(held_out_seeds(3, 64))
    assert pv.push_walks(3, "default") == walks  # fixed for the run
    assert {w[1] for w in pv.push_walks(4, "default")} != seeds
    with pytest.raises(ValueError, match="disturbances must be one of"):
        pv.push_walks(3, "stormy")


def test_the_sturdy_champion_tracks_best_among_those_that_take_pushes():
    def record(rms):
        return [ValidationWalk(120.0, True, 1.0, 1.0, rms, rms, 0.1, 0.1).to_list()] * 4

    incumbent, tracker, sturdy = record(0.04), record(0.02), record(0.03)
    records = [incumbent, tracker, sturdy]
    assert select_champion(records, "smooth")[0] == 1
    # the tracker gives way to pushes: of those within a push of the best, sturdy tracks best
    assert select_champion(records, "sturdy", push_scores=[12, 7, 11], best_push=12)[0] == 2
    assert select_champion(records, "sturdy", push_scores=[12, 11, 9], best_push=12)[0] == 1
    # a better push record earlier in the run raises the bar ...
    assert select_champion(records, "sturdy", push_scores=[9, 7, 8], best_push=9)[0] == 2
    assert select_champion(records, "sturdy", push_scores=[9, 7, 8], best_push=10)[0] == 0
    # ... but never above every candidate that walks as well: the best of them sets it then
    assert sturdy_candidates([0, 1, 2], [9, 7, 8], 14) == [0, 2]
    assert select_champion(records, "sturdy", push_scores=[None, 7, 8], best_push=14)[0] == 1
    with pytest.raises(ValueError, match="push scores"):
        select_champion(records, "sturdy")
    with pytest.raises(ValueError, match="push score for at least one"):
        sturdy_candidates([0, 1], [None, None], 3)


def test_the_sturdy_rule_needs_walks_long_enough_for_its_pushes():
    longest = pv.longest_push_walk_s()
    assert longest == pytest.approx(pv.PUSH_AT_S + 0.75 * gait_facts()[0] + pv.PUSH_WATCH_S)
    with pytest.raises(ValueError, match="max_walk_time_s must be at least"):
        TrainConfig(champion="sturdy", max_walk_time_s=math.floor(longest))
    assert TrainConfig(champion="sturdy").champion == "sturdy"


@pytest.mark.slow
@pytest.mark.ray
def test_a_sturdy_run_logs_push_scores_and_resumes_to_the_same_bits(tmp_path, experiment,
                                                                   shared_ray):
    tiny = ["--agent", "gafrl-b", "--seed", "4", "--population", "3", "--scenarios", "1",
            "--window-s", "0.4", "--validation-seeds", "1", "--max-walk-time-s", "9.5",
            "--held-out-seeds", "1", "--champion", "sturdy", "--keep-going", "--quiet",
            "--workers", "2"]
    train_main([*tiny, "--max-generations", "2", "--out", str(tmp_path / "whole")])
    resumed = [*tiny, "--out", str(tmp_path / "resumed")]
    train_main([*resumed, "--max-generations", "1"])
    train_main([*resumed, "--max-generations", "2", "--resume"])
    whole = (tmp_path / "whole" / "generations.csv").read_bytes()
    assert (tmp_path / "resumed" / "generations.csv").read_bytes() == whole
    rows = pd.read_csv(tmp_path / "whole" / "generations.csv")
    best = 2 * pv.PUSH_VALIDATION_SEEDS * pv.PUSH_PHASES
    assert rows["validation_push_score"].between(0, best).all()
    # every candidate walked its validation seed and, eligible, its push walks
    per_walk = rows["episodes_total"].diff().fillna(rows["episodes_total"])
    assert (per_walk >= 3 * 2 + 4 * pv.PUSH_VALIDATION_SEEDS * pv.PUSH_PHASES).iloc[0]
    # the experiment reads the final champion's push walks back from the checkpoint
    survived = experiment("champion_validation").final_pushes(tmp_path / "whole")
    assert sum(survived.values()) <= 4 * pv.PUSH_VALIDATION_SEEDS * pv.PUSH_PHASES
    score = (min(survived["forward"], survived["backward"])
             + min(survived["left"], survived["right"]))
    assert score == rows["validation_push_score"].iloc[-1]


@pytest.mark.slow
@pytest.mark.ray
def test_under_the_start_floor_no_candidate_below_the_start_takes_pushes(tmp_path, shared_ray):
    """--champion sturdy --champion-floor start: push walks go only to candidates the choice
    may pick (``choice_floor``), so none walks fewer validation seeds than the start."""
    out = tmp_path / "floor"
    train_main(["--agent", "gafrl-b", "--seed", "4", "--population", "3", "--scenarios", "1",
                "--window-s", "0.4", "--validation-seeds", "3", "--max-walk-time-s", "9.5",
                "--held-out-seeds", "1", "--champion", "sturdy", "--champion-floor", "start",
                "--start", "law", "--fuzzy-surface", "free", "--ranking", "graded-tracking",
                "--champion-shrink", "1", "--keep-going", "--quiet", "--workers", "2",
                "--max-generations", "3", "--out", str(out)])
    memory = json.loads((out / "checkpoint.json").read_text())["state"]["memory"]
    cache, pushed = memory["validation"], memory["push_validation"]
    start = successes_of(cache[memory["start_pair"]], "sturdy")
    assert pushed and memory["start_pair"] in pushed
    assert min(successes_of(cache[k], "sturdy") for k in pushed) >= start
    assert any(successes_of(r, "sturdy") < start for r in cache.values())  # some were not
