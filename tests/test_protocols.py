"""The fitness protocols: paper kept bit for bit, and what the robust protocol promises."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from biped_marl.agents.agent_types import get_agent_type, initial_critic, start_genome
from biped_marl.agents.asn import expert_genome
from biped_marl.env import BipedWalkEnv
from biped_marl.workers.cli import parse_train_args, train_main
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.recipes import get_recipe
from biped_marl.workers.evaluation.rollouts import AGENTS, rollout
from biped_marl.workers.pool.ray_pool import InProcessPool, WorkerPool
from biped_marl.workers.pool.task_streams import SequentialStream
from biped_marl.workers.training.validation import (best_record, choice_floor, lookahead, pair_key,
                                           successes_of)
from biped_marl.workers.training.ranking import RANKINGS
from biped_marl.workers.training.protocols import (GenerationContext, RobustProtocol, ValidationWalk,
                                          ranks, select_champion, smooth_enough, walk_record,
                               survival_key)
from biped_marl.workers.evaluation.seeds import validation_seeds
from biped_marl.workers.training.trainer import Trainer
from biped_marl.workers.training.run_folder import load_run

GOLDEN = Path(__file__).resolve().parent / "golden"
PAPER_GOLDEN = ["--protocol", "paper", "--seed", "7", "--population", "8", "--window-s", "1.5",
                "--max-generations", "3", "--max-walk-time-s", "4", "--held-out-seeds", "3",
                "--keep-going", "--quiet", "--workers", "2"]
TINY = ["--agent", "gafrl-b", "--seed", "4", "--population", "3", "--scenarios", "2",
        "--window-s", "0.4", "--validation-seeds", "2",
        "--max-walk-time-s", "1.5", "--held-out-seeds", "1", "--quiet"]
"""A tiny robust run under the default."""
LAW_START = [*TINY, "--recipe", "law-start"]
"""The same run as the "started at the answer" baseline (recipe ``law-start``)."""


@pytest.mark.parametrize("agent", ["gafrl-b", "garl"])
def test_paper_protocol_is_unchanged_against_the_golden_run(tmp_path, agent, shared_ray):
    out = tmp_path / agent
    train_main(["--agent", agent, "--out", str(out), *PAPER_GOLDEN])
    golden = f"paper_{agent}_seed7"
    assert (out / "generations.csv").read_bytes() == \
        (GOLDEN / f"{golden}_generations.csv").read_bytes()
    expected = pd.read_csv(GOLDEN / f"{golden}_held_out.csv")
    held_out = pd.read_csv(out / "held_out.csv")[expected.columns]
    assert held_out.to_csv(index=False) == expected.to_csv(index=False)


class _Recorder:
    """Runs tasks on the real pool and keeps them for inspection."""

    def __init__(self, pool):
        self.pool, self.calls = pool, []

    def __call__(self, tasks, on_result=None):
        self.calls.append(tasks)
        return self.pool.map(tasks, on_result=on_result)


@pytest.fixture(scope="module")
def robust_generation(tmp_path_factory):
    config, _, _ = parse_train_args([*TINY, "--out", str(tmp_path_factory.mktemp("g"))])
    agent_type = get_agent_type(config.agent_type)
    rng = np.random.default_rng(0)
    pops = {a: expert_genome() + rng.normal(0, 1.0, (3, 17)) * np.r_[np.full(10, 0.1),
                                                                     np.ones(7)]
            for a in AGENTS}
    critics = {a: initial_critic(agent_type, rng) for a in AGENTS}
    memory: dict = {}
    with InProcessPool(config.env_config_dict()) as pool:  # Ray adds nothing here
        recorder = _Recorder(pool)
        ctx = GenerationContext(config=config, generation=0, actor_kind="fuzzy",
                                map=recorder, incumbent={a: expert_genome() for a in AGENTS},
                                memory=memory, learn=Trainer._learn)
        outcome = RobustProtocol().generation(ctx, pops, critics)
    # the rollouts came in one map call, the validation walks one per call (no stream)
    calls = [recorder.calls[0], [t for call in recorder.calls[1:] for t in call]]
    return config, pops, calls, outcome, memory


def test_robust_every_evaluation_sees_the_same_scenario_seeds(robust_generation):
    config, pops, calls, _, _ = robust_generation
    rollouts = calls[0]
    assert len(rollouts) == 2 * 3 * config.options.scenarios  # both agents, each genome, K seeds
    seeds_by_genome = {}
    for k in range(0, len(rollouts), config.options.scenarios):
        block = rollouts[k:k + config.options.scenarios]
        seeds_by_genome[k] = [t[1]["seed"] for t in block]
        assert all(t[1]["max_time_s"] == config.options.window_s for t in block)
    assert len({tuple(s) for s in seeds_by_genome.values()}) == 1
    assert len(set(next(iter(seeds_by_genome.values())))) == config.options.scenarios


def test_robust_each_genome_walks_with_the_other_agents_champion(robust_generation):
    config, pops, calls, _, _ = robust_generation
    for n, (_, kwargs) in enumerate(calls[0]):
        agent_index, i = divmod(n // config.options.scenarios, 3)
        evaluated, partner = AGENTS[agent_index], AGENTS[1 - agent_index]
        assert np.array_equal(kwargs["genomes"][evaluated], pops[evaluated][i])
        assert np.array_equal(kwargs["genomes"][partner], expert_genome())


def test_robust_champion_is_the_validated_best(robust_generation):
    config, _, calls, outcome, memory = robust_generation
    seeds = validation_seeds(config.seed, config.options.validation_seeds)
    validation = calls[1]
    assert [t[1]["seed"] for t in validation[:len(seeds)]] == seeds
    assert all(t[1]["max_time_s"] == config.max_walk_time_s for t in validation)
    records = memory["validation"]
    assert len(records) == len(validation) // len(seeds)  # every fresh candidate cached
    index, successes, walked = select_champion(list(records.values()), "smooth",
                                               best_record(records))
    assert successes >= max(sum(w[1] for w in r) for r in records.values()) - 1
    assert (outcome.row["validation_successes"], outcome.row["validation_walk_time_s"]) == \
        pytest.approx((successes, walked))
    record = list(records.values())[index]
    assert all(len(w) == 8 for w in record)  # walks keep their quality figures
    assert outcome.success == (successes == len(seeds) and smooth_enough(record))
    for n, name in enumerate(("zmp_rms_x_m", "zmp_rms_y_m", "chatter_x_share",
                              "chatter_y_share")):  # the champion's quality, logged
        assert outcome.row[f"validation_{name}"] == \
            pytest.approx(np.mean([w[4 + n] for w in record]))
    assert 0 < outcome.row["validation_zmp_rms_x_m"] < 0.5


def test_select_champion_needs_every_validation_seed_and_prefers_the_incumbent():
    walked_all = [[120.0, True], [120.0, True]]
    one_fall = [[120.0, True], [40.0, False]]
    assert select_champion([one_fall, walked_all]) == (1, 2, 240.0)
    assert select_champion([walked_all, list(walked_all)])[0] == 0  # tie: the incumbent
    index, successes, _ = select_champion([one_fall, [[119.0, False], [120.0, True]]])
    assert (index, successes) == (1, 1)  # equal successes: the longer total walk (239 s)


def test_the_smooth_champion_prefers_tracking_among_alike_records():
    def walk(time_s, ok, rms, chatter=0.1):
        return ValidationWalk(time_s, ok, 1.0, 1.0, rms, rms, chatter, chatter).to_list()

    ok, fell = (120.0, True), (50.0, False)
    rough = [walk(*ok, 0.08, 0.9)] * 4                     # 4 of 4, chatters
    smooth = [walk(*ok, 0.04)] * 4                         # 4 of 4, tracks
    close = [walk(*ok, 0.03)] * 3 + [walk(*fell, 0.03)]    # 3 of 4: within the slack
    falls = [walk(*ok, 0.01)] * 2 + [walk(*fell, 0.01)] * 2  # 2 of 4: too far behind
    records = [rough, smooth, close, falls]
    assert select_champion(records, "smooth") == (2, 3, 410.0)  # best tracking within 1 seed
    assert select_champion([rough, smooth, falls], "smooth")[0] == 1
    assert select_champion(records, "validated")[0] == 0  # walks alone: the incumbent
    # a better record seen earlier in the run raises the bar for everyone
    assert select_champion([close, falls], "smooth", best_ever=4)[0] == 0
    assert select_champion([falls, close], "smooth", best_ever=4)[0] == 1
    assert smooth_enough(smooth) and not smooth_enough(rough)
    legacy = [[120.0, True, 1.0, 1.0]] * 4  # written before quality was measured
    assert select_champion([legacy, smooth], "smooth")[0] == 1
    assert select_champion([legacy, smooth], "validated")[0] == 0
    assert ValidationWalk.from_list(legacy[0]).zmp_rms_x_m != \
        ValidationWalk.from_list(legacy[0]).zmp_rms_x_m  # NaN: not measured


def test_the_start_floor_keeps_every_seed_the_start_walks():
    def walk(ok, rms):
        return ValidationWalk(120.0 if ok else 50.0, ok, 1.0, 1.0, rms, rms, 0.1,
                              0.1).to_list()

    start = [walk(True, 0.05)] * 3 + [walk(False, 0.05)]     # 3 of 4, tracks worst
    sharper = [walk(True, 0.03)] * 2 + [walk(False, 0.03)] * 2  # 2 of 4: within the slack
    better = [walk(True, 0.04)] * 4                          # 4 of 4
    assert select_champion([start, sharper], "smooth") == (1, 2, 340.0)  # the slack trades
    assert select_champion([start, sharper], "smooth", start_floor=3)[0] == 0  # not below
    assert select_champion([start, sharper, better], "smooth", start_floor=3)[0] == 2
    assert select_champion([sharper], "smooth", start_floor=3)[0] == 0  # none reaches it
    assert select_champion([start, sharper], "validated", start_floor=3)[0] == 0
    assert choice_floor([start, sharper], "smooth", start_floor=3) == 3
    assert choice_floor([sharper], "smooth", start_floor=3) == 2  # as far as one reaches it
    assert choice_floor([start, sharper], "smooth") == 2  # the rule's slack alone


def test_a_survivor_ranks_above_a_faller_whatever_the_critic_says():
    env = BipedWalkEnv(max_walk_time_s=10.0)
    critic = initial_critic(get_agent_type("gafrl-b"), np.random.default_rng(0)).to_dict()
    critics = {a: critic for a in AGENTS}
    good = {a: expert_genome() * np.r_[np.ones(10), np.full(7, 0.45)] for a in AGENTS}
    bad = {a: expert_genome() + np.r_[np.zeros(10), np.full(7, 8.0)] for a in AGENTS}
    seeds = (1, 2)
    survivor = [rollout(env, "fuzzy", good, critics, s, 2.5) for s in seeds]
    faller = [rollout(env, "fuzzy", bad, critics, s, 2.5) for s in seeds]
    env.close()
    assert not any(w.fell for w in survivor) and all(w.fell for w in faller)
    # give the faller the best critic score possible: survival still comes first
    keys = [(*survival_key(survivor), 0.0), (*survival_key(faller), 1e9)]
    fitness = ranks(keys)
    assert fitness[0] > fitness[1]


@pytest.mark.parametrize("tiny, extra", [(TINY, []),
                                         (TINY, ["--agent", "cmaes-fuzzy", "--population", "4"]),
                                         (LAW_START, [])],
                         ids=["gafrl-b", "cmaes-fuzzy", "law-start"])
def test_robust_runs_are_identical_with_one_or_two_workers_and_after_resume(tmp_path, tiny,
                                                                          extra, shared_ray):
    base = [*tiny, *extra, "--max-generations", "3", "--keep-going"]
    train_main([*base, "--out", str(tmp_path / "w2"), "--workers", "2"])
    train_main([*base, "--out", str(tmp_path / "w1"), "--workers", "1"])
    resumed = tmp_path / "resumed"
    stopped = [*tiny, *extra, "--keep-going", "--out", str(resumed), "--workers", "2"]
    train_main([*stopped, "--max-generations", "1"])
    train_main([*stopped, "--max-generations", "3", "--resume"])
    reference = (tmp_path / "w2" / "generations.csv").read_bytes()
    assert (tmp_path / "w1" / "generations.csv").read_bytes() == reference
    assert (resumed / "generations.csv").read_bytes() == reference
    curve = (tmp_path / "w2" / "curve.csv").read_bytes()  # the learning curve too
    assert (tmp_path / "w1" / "curve.csv").read_bytes() == curve
    assert (resumed / "curve.csv").read_bytes() == curve
    rows = pd.read_csv(tmp_path / "w2" / "generations.csv")
    assert len(rows) == 3 and (rows["validation_seeds"] == 2).all()
    ranking = load_run(tmp_path / "w2")[0].options.ranking
    assert ranking == ("graded-margin-capped" if tiny is LAW_START else "graded-tracking")
    for plane in "xy":  # the share of genome pairs each key of the ranking decided
        decided = rows[[f"decided_by_{f}_{plane}" for f in (*RANKINGS[ranking], "tie")]]
        assert np.allclose(decided.sum(axis=1), 1.0) and (decided >= 0).all().all()
    assert bool([c for c in rows.columns if c.startswith("decided_by_margin")]) == \
        (tiny is LAW_START)
    # a success walks every validation seed (and, under the smooth champion, balances
    # smoothly on them: a record of 2 of 2 may still not be one)
    assert (~rows["success"] | (rows["validation_successes"] == 2)).all()


def test_the_start_floor_remembers_the_start_and_never_goes_below_its_record(tmp_path,
                                                                          shared_ray):
    """--champion-floor start: the run's memory keeps the start pair's key (the law on both
    agents), its validation record is cached, and no champion walks fewer seeds than it."""
    out = tmp_path / "floor"
    train_main([*TINY, "--start", "law", "--champion-floor", "start", "--max-generations",
                "3", "--keep-going", "--validation-seeds", "4", "--max-walk-time-s", "3",
                "--out", str(out), "--workers", "2"])
    memory = json.loads((out / "checkpoint.json").read_text())["state"]["memory"]
    law = get_agent_type("gafrl-b")  # the TINY agent
    start = {a: start_genome(law.actor, "law") for a in AGENTS}
    assert memory["start_pair"] == pair_key(start)
    floor = successes_of(memory["validation"][memory["start_pair"]])
    rows = pd.read_csv(out / "generations.csv")
    assert (rows["validation_successes"] >= floor).all()
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["overrides"]["champion_floor"] == "start"


def test_the_start_floor_is_a_robust_option_and_off_by_default(capsys):
    with pytest.raises(SystemExit):
        parse_train_args(["--champion-floor", "start", "--protocol", "paper"])
    assert "has no option champion_floor" in capsys.readouterr().err
    assert parse_train_args(["--champion-floor", "start"])[0].options.champion_floor == "start"
    assert TrainConfig().options.champion_floor == "none"  # the default: no floor
    assert get_recipe("law-start").options.champion_floor == "start"


def test_budget_stops_a_run(tmp_path, shared_ray):
    summary = train_main([*TINY, "--max-generations", "50", "--keep-going",
                          "--max-sim-seconds", "10", "--out", str(tmp_path / "b"),
                          "--workers", "2"])
    rows = pd.read_csv(tmp_path / "b" / "generations.csv")
    assert summary["iterations"] == len(rows) < 50
    assert rows["sim_seconds_total"].iloc[-2] < 10 <= rows["sim_seconds_total"].iloc[-1] \
        if len(rows) > 1 else rows["sim_seconds_total"].iloc[-1] >= 10


def test_frl_types_accept_only_the_paper_protocol(capsys):
    with pytest.raises(SystemExit) as exc:
        parse_train_args(["--agent", "frl-a", "--protocol", "robust"])
    assert exc.value.code == 2 and "only" in capsys.readouterr().err
    config, _, _ = parse_train_args(["--agent", "frl-a"])
    assert config.protocol == "paper"


def test_resume_refuses_a_changed_protocol(tmp_path, shared_ray):
    out = tmp_path / "p"
    train_main([*TINY, "--max-generations", "1", "--keep-going", "--out", str(out),
                "--workers", "1"])
    paper = [a for a in TINY if a not in ("--scenarios", "--validation-seeds", "2")]
    config, _, _ = parse_train_args([*paper, "--protocol", "paper", "--out", str(out)])
    with WorkerPool(config.env_config_dict(), workers=1) as pool:
        with pytest.raises(ValueError, match="protocol"):
            Trainer(config, pool, progress=False).run(resume=True)


def test_robust_windows_meet_dense_pushes_and_validation_meets_the_task(robust_generation):
    config, _, calls, _, _ = robust_generation
    interval = config.options.window_push_interval_s
    assert interval == 2.0  # the robust default
    for _, kwargs in calls[0]:
        ranges = kwargs["disturbances"]
        assert tuple(ranges["push_first_s"]) == tuple(ranges["push_interval_s"]) == (1.0, 2.0)
        task = config.env_config_dict()["disturbances"]
        assert {k: v for k, v in ranges.items() if not k.startswith("push_")} == \
            {k: v for k, v in task.items() if not k.startswith("push_")}
        assert ranges["push_impulse_ns"] == task["push_impulse_ns"]
    assert all("disturbances" not in kwargs for _, kwargs in calls[1])  # the task itself


def test_window_push_interval_is_validated_and_kept_out_of_paper(capsys):
    for bad in ("-1", "nan"):
        with pytest.raises(SystemExit) as exc:
            parse_train_args(["--window-push-interval-s", bad])
        assert exc.value.code == 2
        assert "window_push_interval_s" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse_train_args(["--protocol", "paper", "--window-push-interval-s", "2"])
    assert "has no option window_push_interval_s" in capsys.readouterr().err
    config, _, _ = parse_train_args(["--window-push-interval-s", "0"])
    assert config.window_disturbances_dict() is None


def test_a_saved_config_differing_in_a_field_names_it():
    from biped_marl.workers.training.run_folder import changed_fields

    wanted = TrainConfig(agent_type="gafrl-c").result_affecting()
    saved = {**wanted, "held_out_seeds": 3}
    assert changed_fields(json.loads(json.dumps(saved)), wanted) == ["held_out_seeds"]
    assert changed_fields(json.loads(json.dumps(wanted)), wanted) == []


def _round_by_round_race(ctx, fresh, seeds, critics, known):
    """The validation race without look-ahead, on ``ctx.map``: the oracle of the race."""
    from biped_marl.workers.training.protocols import RACE_SEEDS, _rollout_task

    records, traces, active, walks_all = {k: [] for _, k in fresh}, {}, list(fresh), []
    floor = max((sum(bool(w[1]) for w in r) for r in known), default=0)
    for start in range(0, len(seeds), RACE_SEEDS):
        batch = seeds[start:start + RACE_SEEDS]
        tasks = [_rollout_task(ctx, genomes, critics, seed, ctx.config.max_walk_time_s, n,
                               record=start == 0 and m == 0, keep_transitions=False)
                 for n, ((genomes, _), (m, seed)) in enumerate(
                     (c, s) for c in active for s in enumerate(batch))]
        walks = ctx.map(tasks)
        walks_all += walks
        for j, (_, k) in enumerate(active):
            mine = walks[j * len(batch):(j + 1) * len(batch)]
            traces.setdefault(k, mine[0].trace)
            records[k] += [walk_record(w, "smooth") for w in mine]
        left = len(seeds) - start - len(batch)
        floor = max([floor] + [sum(w[1] for w in records[k]) for _, k in active])
        margin = 1
        active = [(g, k) for g, k in active
                  if sum(w[1] for w in records[k]) + left >= floor - margin]
        if not active:
            break
    return walks_all, {k: (traces.get(k), records[k]) for _, k in fresh}


def test_racing_ahead_on_a_stream_matches_the_round_by_round_race(shared_ray):
    """The race walks rounds ahead (more of them for a larger pool); on the pool's
    TaskStream and on a SequentialStream, told of 2 or of 64 workers, its records, counted
    walks and their order must be the round-by-round race's, with some candidates dropped
    on the way."""
    config, _, _ = parse_train_args([*TINY, "--validation-seeds", "6",
                                     "--max-walk-time-s", "3", "--out", "unused"])
    rng = np.random.default_rng(5)
    expert = expert_genome()
    fresh = []
    for n in range(4):  # two sound candidates and two that fall at once
        spread = 0.05 if n < 2 else 25.0
        genomes = {a: expert + rng.normal(0, spread, 17) for a in AGENTS}
        fresh.append((genomes, f"candidate{n}"))
    critic = initial_critic(get_agent_type(config.agent_type), rng).to_dict()
    critics = {a: critic for a in AGENTS}
    seeds = validation_seeds(config.seed, config.options.validation_seeds)
    with WorkerPool(config.env_config_dict(), workers=2) as pool:
        outcomes = []
        incumbent = [[3.0, True, 0.0, 0.0]] * 4  # an incumbent with 4 successes
        for race, stream, workers in ((_round_by_round_race, None, 2),
                                      (RobustProtocol._race, None, 2),
                                      (RobustProtocol._race, pool.stream, 2),
                                      (RobustProtocol._race, None, 64),
                                      (RobustProtocol._race, pool.stream, 64)):
            ctx = GenerationContext(config=config, generation=0, actor_kind="fuzzy",
                                    map=pool.map, incumbent={}, memory={},
                                    learn=Trainer._learn, stream=stream, workers=workers)
            outcomes.append(race(ctx, fresh, seeds, critics, [incumbent]))
    (walks_a, records_a) = outcomes[0]
    for walks_b, records_b in outcomes[1:]:
        assert [(w.steps, w.walk_time_s, w.fell) for w in walks_a] == \
            [(w.steps, w.walk_time_s, w.fell) for w in walks_b]
        assert {k: r for k, (_, r) in records_a.items()} == \
            {k: r for k, (_, r) in records_b.items()}
    lengths = sorted(len(r) for _, r in records_a.values())
    assert lengths[0] < len(seeds) == lengths[-1]  # someone was dropped, someone walked all


def test_the_race_looks_ahead_far_enough_to_keep_a_large_pool_busy():
    assert lookahead(1, 1) == lookahead(2, 1) == 2  # the pool's own two rounds ahead
    assert lookahead(16, 1) == 16  # one candidate, 2 walks a round: 32 walks in flight
    assert lookahead(64, 3) == 22
    assert lookahead(2, 0) == 2


def test_the_cmaes_baseline_is_robust_gafrl_c_with_another_search(tmp_path, capsys, shared_ray):
    with pytest.raises(SystemExit) as exc:
        parse_train_args(["--agent", "cmaes-fuzzy", "--protocol", "paper"])
    assert exc.value.code == 2 and "accepts only a robust recipe" in capsys.readouterr().err
    config, _, _ = parse_train_args(["--agent", "cmaes-fuzzy"])
    reference, _, _ = parse_train_args(["--agent", "gafrl-c"])
    assert config.protocol == "robust"
    assert config.env_config_dict() == reference.env_config_dict()  # gafrl-c's feedback
    assert get_agent_type("cmaes-fuzzy").critic == get_agent_type("gafrl-c").critic
    out = tmp_path / "c"
    train_main([*TINY, "--agent", "cmaes-fuzzy", "--population", "4", "--max-generations", "2",
                "--keep-going", "--out", str(out), "--workers", "2"])
    import json
    state = json.loads((out / "checkpoint.json").read_text())["state"]
    assert all(state["ga"][a]["kind"] == "cmaes" for a in AGENTS)
    assert not list(out.glob("*.pkl"))


def test_an_odd_surface_run_walks_and_exports_a_champion_without_offset(tmp_path, shared_ray):
    from biped_marl.agents.agent_types import actor_from_genome

    out = tmp_path / "odd"
    summary = train_main([*TINY, "--agent", "gafrl-c", "--fuzzy-surface", "odd",
                          "--max-generations", "2", "--keep-going", "--out", str(out),
                          "--workers", "2"])
    policy = json.loads((out / "policy.json").read_text())
    assert policy["actor_kind"] == "fuzzy-odd" and summary["iterations"] == 2
    exports = np.load(out / "export_final.npz")
    for agent in AGENTS:
        genome = np.asarray(policy["agents"][agent]["genome"], dtype=float)
        assert actor_from_genome("fuzzy-odd", genome).act(0.0, 0.0) == 0.0
        centres = exports[f"{agent}/actor/output_centres_deg"]
        assert np.array_equal(centres, -centres[::-1])
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["overrides"]["fuzzy_surface"] == "odd"


def test_a_law_start_run_starts_its_population_at_the_gain_matched_table3(tmp_path, shared_ray):
    from biped_marl.agents.agent_types import start_genome

    out = tmp_path / "law"
    train_main([*TINY, "--agent", "gafrl-b", "--start", "law", "--max-generations", "1",
                "--keep-going", "--out", str(out), "--workers", "2"])
    start = np.load(out / "export_initial.npz")
    law = start_genome("fuzzy", "law")
    for agent in AGENTS:
        assert np.array_equal(start[f"{agent}/actor/input1_centres"], law[:5])
        assert np.array_equal(start[f"{agent}/actor/input2_centres"], law[5:10])
    assert load_run(out)[0].options.start == "law"


def test_an_in_process_pool_trains_the_same_bytes_as_ray(tmp_path, shared_ray):
    """The seam for tests and scripts: a run on InProcessPool (no Ray) writes the
    generations.csv that the same run writes on two Ray workers."""
    argv = [*TINY, "--max-generations", "2", "--keep-going"]
    train_main([*argv, "--workers", "2", "--out", str(tmp_path / "ray")])
    config, _, _ = parse_train_args([*argv, "--out", str(tmp_path / "here")])
    with InProcessPool(config.env_config_dict()) as pool:
        Trainer(config, pool, progress=False).run()
    assert (tmp_path / "here" / "generations.csv").read_bytes() == \
        (tmp_path / "ray" / "generations.csv").read_bytes()


def test_the_next_generations_windows_run_during_the_race_and_change_no_byte(tmp_path,
                                                                             shared_ray):
    """On Ray, generation g + 1's windows fill the actors the validation race leaves idle;
    the next generation takes those results instead of walking them again. Without actors
    (InProcessPool) nothing runs ahead, and both runs write the same generations.csv."""
    argv = [*TINY, "--max-generations", "3", "--keep-going", "--validation-seeds", "6"]
    train_main([*argv, "--workers", "2", "--out", str(tmp_path / "ray")])
    timings = pd.read_csv(tmp_path / "ray" / "timings.csv")
    assert timings["tasks_ahead"].iloc[0] == 0  # nothing ran ahead of the first generation
    assert timings["tasks_ahead"].iloc[1:].sum() > 0  # the race left actors idle
    config, _, _ = parse_train_args([*argv, "--out", str(tmp_path / "here")])
    with InProcessPool(config.env_config_dict()) as pool:
        Trainer(config, pool, progress=False).run()
    assert (pd.read_csv(tmp_path / "here" / "timings.csv")["tasks_ahead"] == 0).all()
    assert (tmp_path / "here" / "generations.csv").read_bytes() == \
        (tmp_path / "ray" / "generations.csv").read_bytes()
    assert (tmp_path / "here" / "curve.csv").read_bytes() == \
        (tmp_path / "ray" / "curve.csv").read_bytes()


@pytest.mark.slow
def test_loggers_see_every_generation_and_the_end_and_change_nothing(tmp_path):
    """The Trainer's logger hooks: called after each generation with the state so far and
    once at the end; the progress line writes to its stream; the bytes do not change."""
    import io

    from biped_marl.workers.training.progress import ProgressLine

    class Seen:
        def __init__(self):
            self.generations, self.finished = [], 0

        def generation(self, state, config):
            self.generations.append((state.generation, len(state.rows)))

        def finish(self):
            self.finished += 1

    argv = [*TINY, "--max-generations", "2", "--keep-going"]
    outputs = []
    for name, loggers in (("plain", []), ("logged", None)):
        config, _, _ = parse_train_args([*argv, "--out", str(tmp_path / name)])
        with InProcessPool(config.env_config_dict()) as pool:
            seen, line = Seen(), io.StringIO()
            Trainer(config, pool, progress=False,
                    loggers=loggers if loggers is not None else [seen, ProgressLine(pool, line)]
                    ).run()
        outputs.append((tmp_path / name / "generations.csv").read_bytes())
    assert seen.generations == [(1, 1), (2, 2)] and seen.finished == 1
    assert "gen 2" in line.getvalue() and line.getvalue().endswith("\n")
    assert outputs[0] == outputs[1]


def _walks(successes: list[bool]) -> list[list]:
    return [ValidationWalk(120.0 if s else 3.0, s, 1.0, 1.0, 0.03, 0.04, 0.1, 0.1).to_list()
            for s in successes]

class _EagerBackground(SequentialStream):
    """A stream whose background tasks run at once when queued: every piece of work ahead
    finishes before the race goes on (the schedule of an idle pool, without its timing)."""

    def put_background(self, key, task) -> None:
        self.background_results[key] = self.run_tasks([task])[0]


class _EagerPool(InProcessPool):
    def stream(self):
        return _EagerBackground(self.map)


@pytest.mark.slow
def test_the_next_race_walks_ahead_when_the_pool_is_idle_and_changes_no_byte(tmp_path):
    """With work ahead run at once, the next generation takes its windows and its best
    pair's validation walks from the last one; its records are those of walking them."""
    argv = [*TINY, "--max-generations", "5", "--keep-going", "--validation-seeds", "6"]
    runs, learned = {}, {}
    for name, pool_class in (("eager", _EagerPool), ("here", InProcessPool)):
        config, _, _ = parse_train_args([*argv, "--out", str(tmp_path / name)])
        with pool_class(config.env_config_dict()) as pool:
            Trainer(config, pool, progress=False).run()
        timings = pd.read_csv(tmp_path / name / "timings.csv")
        runs[name], learned[name] = timings["tasks_ahead"], timings["windows_learned_ahead"]
    windows = 2 * 3 * 2  # agents × population × scenarios
    # the critics learned each later generation's windows as they came in, during the race
    assert learned["eager"].tolist() == [0] + [windows] * 4
    assert (learned["here"] == 0).all()
    assert runs["eager"].iloc[0] == 0 and (runs["eager"].iloc[1:] >= windows).all()
    assert (runs["eager"] > windows).any()  # a race took walks of the last generation
    assert (runs["here"] == 0).all()
    for name in ("generations.csv", "curve.csv", "held_out.csv"):
        assert (tmp_path / "eager" / name).read_bytes() == (tmp_path / "here" / name).read_bytes()


class _Result:
    """A window result as the learner reads it: per agent, its transitions."""

    def __init__(self, agent, value):
        from types import SimpleNamespace

        self.agents = {agent: SimpleNamespace(transitions=value)}


def test_the_streaming_learner_learns_in_task_order_whatever_the_order_of_arrival():
    from biped_marl.workers.training.learning_ahead import Adopted, StreamingLearner

    agents = ["agent_x", "agent_y", "agent_x", "agent_x", "agent_y"]
    copies = {"agent_x": [], "agent_y": []}
    learner = StreamingLearner(lambda critic, t: critic.append(t), copies, agents,
                               [b"k%d" % n for n in range(5)])
    for n in (3, 1, 4, 0, 3, 2):  # out of order, one twice
        learner.feed(n, _Result(agents[n], n))
    theirs = {"agent_x": ["old"], "agent_y": ["old"]}
    adopted = Adopted(learner, theirs)
    assert adopted.join() >= 0 and adopted.done and learner.fed == 5
    assert theirs == {"agent_x": [0, 2, 3], "agent_y": [1, 4]}
    assert learner.keys == (b"k0", b"k1", b"k2", b"k3", b"k4")


def test_a_cancelled_or_failing_streaming_learner_says_so_on_join():
    from biped_marl.workers.training.learning_ahead import StreamingLearner

    learner = StreamingLearner(lambda critic, t: None, {"agent_x": []}, ["agent_x"] * 3,
                               [b"a", b"b", b"c"])
    learner.feed(0, _Result("agent_x", 0))
    learner.cancel()
    with pytest.raises(RuntimeError, match="after cancel"):
        learner.join()

    def broken(critic, transitions):
        raise ValueError("TD update failed")

    failing = StreamingLearner(broken, {"agent_x": []}, ["agent_x"], [b"a"])
    failing.feed(0, _Result("agent_x", 0))
    with pytest.raises(ValueError, match="TD update failed"):
        failing.join()
