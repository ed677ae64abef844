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


def ablation_args(root: Path, out: Path) -> list[str]:
    return ["--seeds", "0", "--root", str(root), "--push-root", str(BALANCE / "push"),
            "--law-push", str(BALANCE / "push" / "linear"), "--out", str(out)]


def test_the_ablation_reads_every_row_from_a_folder_trained_as_the_row_says(experiment,
                                                                             tmp_path):
    ablation = experiment("balance_ablation")
    table = ablation.main(ablation_args(BALANCE, tmp_path / "ablation.csv"))
    assert list(table["row"]) == list(ablation.ROWS)
    written = pd.read_csv(tmp_path / "ablation.csv")
    assert list(written["row"]) == list(ablation.ROWS)
    for _, row in table.iterrows():
        folder = BALANCE / row["run"]
        if row["met"] == "not run":
            assert not (folder / "summary.json").exists()
            continue
        walks = pd.read_csv(folder / "held_out.csv")["success"].sum()
        assert row["walks"] == walks, row["run"]
    # the default's champion is the first row, and its paired difference is not listed
    assert table.iloc[0]["run"] == "tracking-gafrl-c-seed0"


def test_the_ablation_refuses_a_folder_trained_under_other_options(experiment, tmp_path):
    ablation = experiment("balance_ablation")
    impostor = tmp_path / "sturdy-gafrl-c-seed0"  # the row says --champion sturdy
    impostor.mkdir()
    for name in ("config.json", "summary.json"):
        shutil.copy(BALANCE / "tracking-gafrl-c-seed0" / name, impostor / name)
    with pytest.raises(SystemExit, match=r"sturdy-gafrl-c-seed0 is not the row 'sturdy "
                                         r"champion'.*champion='smooth' \(row: 'sturdy'\)"):
        ablation.main(ablation_args(tmp_path, tmp_path / "ablation.csv"))
    assert not (tmp_path / "ablation.csv").exists()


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


def test_two_runs_part_where_a_logged_column_other_than_fitness_differs(experiment, tmp_path):
    influence = experiment("critic_influence")
    rows = pd.read_csv(FIXTURE / "generations.csv")
    folders = {}
    for name, changed in (("same", rows), ("scored", rows.assign(best_fitness_x=-1.0)),
                          ("parted", rows.assign(sim_seconds_total=rows["sim_seconds_total"]
                                                 + (rows["generation"] >= 2)))):
        folders[name] = tmp_path / name
        folders[name].mkdir()
        changed.to_csv(folders[name] / "generations.csv", index=False)
    assert influence.parting_generation(FIXTURE, folders["same"]) is None
    assert influence.parting_generation(FIXTURE, folders["scored"]) is None  # critics' scores
    assert influence.parting_generation(FIXTURE, folders["parted"]) == 2


@pytest.mark.slow
def test_the_run_index_lists_what_each_folder_was_trained_with(experiment, tmp_path):
    index = experiment("run_index")
    root = tmp_path / "runs"
    shutil.copytree(FIXTURE, root / "tiny")
    unfinished = root / "stopped"
    unfinished.mkdir()
    for name in ("config.json", "checkpoint.json"):
        shutil.copy(FIXTURE / name, unfinished / name)
    shutil.copytree(BALANCE / "start-law-wide-odd-seed2", root / "replayed")
    shutil.copytree(FIXTURE, root / "curated")
    (root / "curated" / "checkpoint.json").unlink()
    table = index.main([str(root), "--out", str(tmp_path / "README.md")])
    assert table.set_index("folder").loc["replayed", "held-out (law)"] == \
        "replay of law-odd-floor-gafrl-b-seed2: the start pair of --start law-wide"
    tiny = table.set_index("folder").loc["tiny"]
    summary = json.loads((FIXTURE / "summary.json").read_text())
    walks = {e["controller"]: e["successes"] for e in summary["held_out"]}
    assert tiny["agent"] == "gafrl-a" and tiny["seed"] == 0 and tiny["protocol"] == "robust"
    assert "--population 4" in tiny["options"] and "--held-out-seeds 2" in tiny["options"]
    assert "--out" not in tiny["options"] and "--workers" not in tiny["options"]
    assert tiny["held-out (law)"] == f"{walks['champion']} ({walks['linear']})"
    assert table.set_index("folder").loc["stopped", "held-out (law)"] == "unfinished"
    kept = table.set_index("folder")["checkpoint"]
    assert (kept["tiny"], kept["curated"], kept["stopped"], kept["replayed"]) == \
        ("kept", "not kept", "", "")
    page = (tmp_path / "README.md").read_text()
    assert page.startswith("# Run folders") and "| tiny | gafrl-a |" in page
    with pytest.raises(SystemExit, match="holds no run folder"):
        index.main([str(tmp_path / "README.md").replace("README.md", "empty")])


@pytest.mark.slow
def test_the_surface_profile_reads_the_laws_gain_and_a_champions_local_gain(experiment,
                                                                            capsys):
    profile = experiment("surface_profile")
    run = BALANCE / "tracking-gafrl-c-seed0"
    rows = profile.main(["linear", str(run), "--errors", "0.01", "0.5"])
    law = [r for r in rows if r["source"] == "linear"]
    assert all(g == pytest.approx(3.0) for r in law for g in r["gains"])
    summary = pd.read_csv(run / "held_out_summary.csv").set_index("controller")
    mine = {r["agent"]: r["gains"] for r in rows if r["source"] == run.name}
    # near the origin the secant gain is the local gain that the held-out summary logs
    assert mine["agent_x"][0] == pytest.approx(summary.loc["champion", "gain1_x"], rel=1e-6)
    assert mine["agent_y"][0] == pytest.approx(summary.loc["champion", "gain1_y"], rel=1e-6)
    with pytest.raises(SystemExit):
        profile.main(["linear", "--errors", "0"])
    with pytest.raises(SystemExit, match="a run folder with a policy.json"):
        profile.main([str(BALANCE / "push")])


@pytest.mark.slow
def test_start_record_reads_the_start_and_the_champion_from_a_committed_run(experiment, capsys):
    """law-odd-gafrl-c-seed2: the start (the law) walked 14 of 16 validation seeds, the
    champion that the smooth rule's slack let in 13, and it walks 37 held-out seeds against
    the law's 43."""
    run = ROOT / "results" / "balance" / "law-odd-gafrl-c-seed2"
    start_record = experiment("start_record")
    with pytest.raises(SystemExit, match="no-such-run is not a run folder"):
        start_record.main([str(run), str(run.parent / "no-such-run")])
    capsys.readouterr()
    table = start_record.main([str(run)])
    row = table.iloc[0]
    assert len(table) == 1 and row["run"] == run.name and row["floor"] == "none"
    assert (row["start_walks"], row["champion_walks"]) == (14, 13)
    assert row["start_cm"] > row["champion_cm"]  # it won on tracking, within the slack
    assert (row["held_out_champion"], row["held_out_law"], row["held_out_gap"]) == (37, 43, -6)
    assert "champion below its start on validation: 1 runs" in capsys.readouterr().out
    assert not row["floor_free"]  # --champion-floor start chose otherwise (42 walks)
    free = start_record.main([str(run.parent / "law-odd-gafrl-c-seed3")]).iloc[0]
    assert free["floor_free"] and free["start_walks"] == free["champion_walks"] == 16


@pytest.mark.slow
def test_floor_convergence_tells_a_floor_run_that_became_the_run_without_it(experiment,
                                                                            capsys):
    """Run seed 0's floor run took the run without the floor's 16-of-16 pair in generation 4
    and was that run from then on; run seed 2's kept a champion the other run did not."""
    balance = ROOT / "results" / "balance"
    convergence = experiment("floor_convergence")
    same = convergence.main([str(balance / "law-odd-floor-gafrl-c-seed0"),
                             str(balance / "law-odd-gafrl-c-seed0")])
    assert same["converged"] and same["generation"] == 16 and same["start_walks"] == 15
    other = convergence.main([str(balance / "law-odd-floor-gafrl-c-seed2"),
                              str(balance / "law-odd-gafrl-c-seed2")])
    assert other["search"] and other["cache"]  # the same search ...
    assert not other["champion"] and not other["converged"]  # ... and another champion
    assert "is the other run from generation 15 on: False" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="not trained alike: they differ in seed"):
        convergence.main([str(balance / "law-odd-floor-gafrl-c-seed0"),
                          str(balance / "law-odd-gafrl-c-seed1")])
    with pytest.raises(SystemExit, match="expected a run under --champion-floor start"):
        convergence.main([str(balance / "law-odd-gafrl-c-seed0"),
                          str(balance / "law-odd-floor-gafrl-c-seed0")])


def test_the_start_pair_is_the_runs_start_genome_decoded_as_its_actors(experiment):
    """The law start's fuzzy pair has the law's local gains (3, 1) at the origin; a run of an
    NN actor has no start pair and is refused by name."""
    from biped_marl.agents.agent_types import actor_from_genome, start_genome
    from biped_marl.agents.linear_law import local_gains

    walks = experiment("start_walks")
    run = BALANCE / "law-odd-floor-gafrl-b-seed2"
    policy = walks.start_policy(run)
    assert policy["actor_kind"] == "fuzzy-odd"
    for agent in ("agent_x", "agent_y"):
        genome = policy["agents"][agent]["genome"]
        assert np.array_equal(genome, start_genome("fuzzy", "law"))
        assert np.allclose(local_gains(actor_from_genome("fuzzy-odd", genome)), (3, 1))
    with pytest.raises(ValueError, match="tracking-garl-seed0: a start pair needs"):
        walks.start_policy(BALANCE / "tracking-garl-seed0")
    champion = json.loads((run / "policy.json").read_text())["agents"]
    frontal = walks.start_policy(run, agents=("agent_y",))["agents"]
    assert np.array_equal(frontal["agent_y"]["genome"], start_genome("fuzzy", "law"))
    assert np.array_equal(frontal["agent_x"]["genome"], champion["agent_x"]["genome"])
    assert not np.array_equal(frontal["agent_x"]["genome"], frontal["agent_y"]["genome"])
    with pytest.raises(ValueError, match=r"agents must be some of .*'agent_z'"):
        walks.start_policy(run, agents=("agent_z",))


@pytest.mark.slow
def test_the_start_walks_replay_the_committed_start_rows_bit_for_bit(experiment, tmp_path,
                                                                      shared_ray, capsys):
    """Walked again in this process on the first 2 held-out seeds, the start pair gives the
    very rows of results/balance/start-law-odd-seed2, and the champion's and law's walks on
    those seeds are read beside them."""
    walks = experiment("start_walks")
    run, out = BALANCE / "law-odd-floor-gafrl-b-seed2", tmp_path / "start"
    with pytest.raises(SystemExit, match="--seeds must lie in 1..50"):
        walks.main([str(run), "--out", str(out), "--seeds", "51"])
    table = walks.main([str(run), "--out", str(out), "--seeds", "2", "--workers", "1"])
    committed = (BALANCE / "start-law-odd-seed2" / "held_out.csv").read_text().splitlines()
    assert (out / "held_out.csv").read_text().splitlines() == committed[:3]
    assert json.loads((out / "config.json").read_text()) == \
        json.loads((run / "config.json").read_text())
    assert json.loads((out / "replay.json").read_text()) == json.loads(
        (BALANCE / "start-law-odd-seed2" / "replay.json").read_text())
    champion = pd.read_csv(run / "held_out.csv")["success"][:2].sum()
    assert table.iloc[0]["champion"] == champion and table.iloc[0]["start"] <= 2
    with pytest.raises(SystemExit, match="exists or is missing; give a new folder"):
        walks.main([str(run), "--out", str(out)])


@pytest.mark.slow
def test_the_start_table_pools_what_the_champions_trade_against_their_start(experiment,
                                                                             capsys):
    """The committed start walks against the floor champions: gafrl-c's run seed 0 walks 3
    seeds its start walks and none it does not; pooled per type, over run seeds 0-2, gafrl-b
    0 seeds against 6 (McNemar p = 0.031), gafrl-c 2 against 4; the six runs together share
    each run seed's held-out seeds, so they are summed (2 against 10) but not tested. A start
    of another run seed is refused."""
    walks = experiment("start_walks")
    runs = ["law-odd-floor-gafrl-c-seed0", "law-odd-floor-gafrl-c-seed1",
            "law-odd-floor-gafrl-c-seed2", "law-odd-gafrl-b-seed0",
            "law-odd-floor-gafrl-b-seed1", "law-odd-floor-gafrl-b-seed2"]
    pairs = [f"{BALANCE / run}={BALANCE / f'start-law-odd-seed{run[-1]}'}" for run in runs]
    table = walks.main(["--table", *pairs]).set_index("run")
    assert tuple(table.loc["law-odd-floor-gafrl-c-seed0", ["start", "champion", "law",
                                                           "champion_only", "start_only"]]) \
        == (46, 43, 45, 0, 3)
    assert (table["champion_only"].sum(), table["start_only"].sum()) == (2, 10)
    out = capsys.readouterr().out
    assert "the 3 runs of gafrl-b: champion 125, start 131; seeds only the champion walks 0, " \
           "only the start 6, McNemar p = 0.031" in out
    assert "the 3 runs of gafrl-c: champion 129, start 131; seeds only the champion walks 2, " \
           "only the start 4, McNemar p = 0.688" in out
    assert "only the start 10 (no McNemar p: runs of one run seed walk the same held-out " \
           "seeds)" in out
    distinct = walks.main(["--table", *pairs[:3]])  # one type: distinct run seeds, tested
    assert len(distinct) == 3 and "over 3 runs: champion 129, start 131; seeds only the " \
        "champion walks 2, only the start 4, McNemar p = 0.688" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="run seed 1, .* is run seed 0"):
        walks.main(["--table", f"{BALANCE / 'law-odd-floor-gafrl-c-seed0'}="
                               f"{BALANCE / 'start-law-odd-seed1'}"])
    with pytest.raises(SystemExit, match="give a run folder to walk, or --table"):
        walks.main([])


@pytest.mark.slow
def test_the_fall_causes_name_the_push_before_each_held_out_fall(experiment, tmp_path, capsys):
    """Every fall of the committed start walks of run seed 0 is listed with the push before
    it, which the env draws for the walk's seed; they all came after a side push toward the
    downhill side (4 of 4), the law's 4 of its 5. A fall before the first push names none."""
    causes = experiment("fall_causes")
    start = BALANCE / "start-law-odd-seed0"
    table = causes.main([str(start), "--law", "--list"]).set_index("walks")
    assert table.loc["start-law-odd-seed0", "falls"] == \
        pd.read_csv(start / "held_out.csv")["fell"].sum() == 4
    assert table.loc["start-law-odd-seed0", "after_downhill_side_push"] == 4
    assert tuple(table.loc["law (3, 1), run seed 0", ["falls", "after_downhill_side_push"]]) \
        == (5, 4)
    assert 0.05 < table.loc["start-law-odd-seed0", "share_of_pushes_walked"] < 0.2
    out = capsys.readouterr().out
    assert "990236870  111.35           1.74        1.32             73" in out
    assert "pooled over 2 walk sets: 9 falls on 6 distinct seeds, 8 (89 %) after a downhill " \
           "side push" in out  # the two share three fallen seeds
    from biped_marl.env import BipedWalkEnv
    from biped_marl.workers.pool.envs import env_config_from_dict
    from biped_marl.workers.training.run_folder import load_run

    env = BipedWalkEnv(env_config_from_dict(load_run(start)[0].env_config_dict()))
    try:
        pushes, roll_deg = causes.episode_pushes(env, 990236870)
        walks = pd.DataFrame({"seed": [990236870, 990236870], "fell": [True, True],
                              "walk_time_s": [111.35, 1.0]}).set_index("seed")
        rows, _, _ = causes.fall_rows(env, walks, 3.0, 1.0)
    finally:
        env.close()
    before = [p for p in pushes if p["start_s"] < 111.35][-1]
    assert roll_deg < 0 < before["downhill_lateral_ns"]  # pushed left, the left side lower
    assert rows[0]["push_before_s"] == round(111.35 - before["start_s"], 2)
    assert rows[1]["push_before_s"] is None and not rows[1]["downhill_side_push"]
    with pytest.raises(SystemExit, match="--within and --lateral must be > 0"):
        causes.main([str(start), "--within", "0"])
    bare = tmp_path / "no-walks"
    bare.mkdir()
    shutil.copy(start / "config.json", bare / "config.json")
    with pytest.raises(SystemExit, match="no-walks: no held_out.csv"):
        causes.main([str(bare)])


@pytest.mark.slow
def test_the_capture_margin_sees_the_champion_depart_from_its_start(experiment, tmp_path, capsys):
    """On the committed walks of run seed 0 the floor champion of gafrl-b keeps its capture
    point closer to the feet's outer edges than its start does, on the seeds both walk, and
    the seeds it loses are those where the start's margin came down furthest; a new walk
    of the law gives the committed figures again."""
    margin = experiment("capture_margin")
    table = pd.read_csv(BALANCE / "margin" / "law-odd-confirm-gafrl-b-seed0.csv")
    summary = margin.summary(table).set_index("controller")
    start, champion = "start-law-odd-seed0", "law-odd-confirm-gafrl-b-seed0"
    assert tuple(summary["walks"]) == (46, 41, 45)  # as their held_out.csv files
    assert summary.loc[champion, "min_cm"] < summary.loc[start, "min_cm"]
    high = float(summary.loc[champion, "min_vs_first_cm"].split("[")[1].split(",")[1][:-1])
    assert high < 0  # the interval of the paired difference lies below 0
    mixed = margin.marginal_seeds(table)
    lost = mixed[mixed["walked by"].str.contains(start) & ~mixed["walked by"].str.contains(
        champion)]
    assert len(lost) == 5 and (lost[f"{start} min cm"] < summary.loc[start, "min_cm"]).all()
    law = table[table["controller"] == "linear"].iloc[0]
    again = margin.walk_table(BALANCE / champion, ["linear"], 1, 1).iloc[0]
    assert again["seed"] == law["seed"] and bool(again["success"]) == bool(law["success"])
    assert again["outer_margin_y_min_m"] == pytest.approx(law["outer_margin_y_min_m"], abs=1e-9)
    with pytest.raises(SystemExit, match="controller 'nothing'"):
        margin.main([str(BALANCE / champion), "--controllers", "nothing"])
    taken = tmp_path / "taken.csv"
    taken.write_text("")
    with pytest.raises(SystemExit, match="exists"):
        margin.main([str(BALANCE / champion), "--controllers", "linear", "--out", str(taken)])


@pytest.mark.slow
def test_the_window_margins_walk_a_runs_training_windows(experiment, tmp_path):
    """The law walked on the scenario windows of a run's first generation: one row per
    controller, every window counted, the margin percentiles in order and inside the feet."""
    windows = experiment("window_margins")
    run = BALANCE / "law-odd-margin-gafrl-b-seed1"
    table = windows.window_table(run, ["linear"], 1, 1)
    config = json.loads((run / "config.json").read_text())["config"]
    row = table.iloc[0]
    assert row["controller"] == "linear" and row["windows"] == config["scenarios"]
    assert 0 <= row["fell"] < row["windows"]
    percentiles = [row[f"p{q}_cm"] for q in windows.PERCENTILES]
    assert percentiles == sorted(percentiles) and 0 < percentiles[0] < 10
    with pytest.raises(SystemExit, match="at least 1"):
        windows.main([str(run), "--controllers", "linear", "--generations", "0"])


@pytest.mark.parametrize("row", [("law-odd-floor-gafrl-c-seed{}", 129),
                                 ("law-odd-capped-gafrl-b-seed{}", 129)])
@pytest.mark.slow
def test_the_rows_the_readme_calls_met_meet_every_target_from_their_committed_runs(
        experiment, capsys, row):
    """The README's rows that meet every target on run seeds 0-2, judged again from the
    committed run folders and push grids by the instrument the README names."""
    folder, pooled_walks = row
    targets = experiment("balance_targets")
    runs = [str(BALANCE / folder.format(seed)) for seed in (0, 1, 2)]
    rows, pooled = targets.main([*runs, "--push-root", str(BALANCE / "push"),
                                 "--law-push", str(BALANCE / "push" / "linear")])
    assert [r["all_ok"] for r in rows] == [True, True, True]
    assert pooled == {"walks": pooled_walks, "law_walks": 132, "pooled_ok": True}
    assert "pooled walks" in capsys.readouterr().out


@pytest.mark.slow
def test_window_design_walks_only_the_runs_and_the_law_when_asked(experiment, capsys):
    """--runs-only: a run's champion and a replay folder's pair, each beside the law (3, 1),
    on the dense windows and the harder ones; nothing of the grid, the expert or the planes."""
    design = experiment("window_design")
    frame = design.main(["--seeds", "2", "--window-s", "1", "--push-scales", "2",
                         "--workers", "1", "--runs-only",
                         "--run", str(BALANCE / "law-odd-capped-gafrl-b-seed0"),
                         "--run", str(BALANCE / "start-law-odd-seed0")])
    assert list(frame["controller"]) == ["linear 3,1", "champion law-odd-capped-gafrl-b-seed0",
                                         "champion start-law-odd-seed0"]
    for label in ("task", "dense", "dense×2"):
        assert frame[f"{label}_survived"].between(0, 2).all()
        assert (frame[f"{label}_time"] <= 1.0 + 1e-9).all()


@pytest.mark.slow
def test_same_search_tells_equal_actors_from_different_ones(experiment, tmp_path, capsys):
    """The committed capped gafrl-b and gafrl-c champions of run seed 0 have the same actors
    bit for bit and different critics; a copy with one actor parameter moved is told apart,
    and so is a generation log that departs at a given generation. A folder without a
    policy is refused by name."""
    same = experiment("same_search")
    first = BALANCE / "law-odd-capped-gafrl-b-seed0"
    second = BALANCE / "law-odd-capped-gafrl-c-seed0"
    same.main([str(first), str(second)])
    out = capsys.readouterr().out
    assert "agent_x actor: equal" in out and "agent_y actor: equal" in out
    assert "agent_x critic: differ" in out
    moved = tmp_path / "moved"
    moved.mkdir()
    policy = json.loads((second / "policy.json").read_text())
    policy["agents"]["agent_y"]["genome"][3] += 0.5
    (moved / "policy.json").write_text(json.dumps(policy))
    log = pd.read_csv(second / "generations.csv")
    log.loc[log["generation"] >= 4, "mean_survived_x"] += 1.0
    log.to_csv(moved / "generations.csv", index=False)
    same.main([str(second), str(moved)])
    out = capsys.readouterr().out
    assert "agent_x actor: equal" in out
    assert "agent_y actor: differ, largest |difference| 0.5" in out
    assert "agent_y critic: equal" in out and "other policy fields that differ: none" in out
    assert "mean_survived_x: differs from generation 4" in out
    assert "sim_seconds_total" not in out
    with pytest.raises(SystemExit, match="empty: no policy.json"):
        same.main([str(tmp_path / "empty"), str(second)])
