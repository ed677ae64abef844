"""Outside learners: the MLP actor a PPO policy exports to, its walks through the project's
evaluator, an outside run folder in the learning-curve report, and PPO itself (slow, with
the ``rl`` extra)."""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.agents.mlp_actor import MlpActor, genome_size
from biped_marl.env import AGENTS

REPO = Path(__file__).resolve().parents[1]


def random_mlp(rng, sizes, low, high, squash=True) -> MlpActor:
    weights = [rng.normal(0, 1 / math.sqrt(n_in), (n_out, n_in))
               for n_in, n_out in zip(sizes[:-1], sizes[1:])]
    biases = [rng.normal(0, 0.1, n_out) for n_out in sizes[1:]]
    return MlpActor(weights, biases, low, high, squash=squash)


def test_mlp_genome_round_trips_and_is_an_actor_kind():
    rng = np.random.default_rng(0)
    actor = random_mlp(rng, [13, 16, 8, 6], -10 * np.ones(6), 10 * np.ones(6))
    genome = actor.genome()
    assert genome.size == genome_size([13, 16, 8, 6])
    again = actor_from_genome("mlp", genome)
    obs = rng.normal(size=13)
    assert np.array_equal(again.action(obs), actor.action(obs))
    assert again.action(obs).dtype == np.float32 and again.action(obs).shape == (6,)


def test_mlp_mean_is_the_plain_network_and_the_action_is_rllibs_unsquash():
    rng = np.random.default_rng(1)
    actor = random_mlp(rng, [2, 32, 32, 1], np.array([-10.0]), np.array([10.0]))
    obs = rng.uniform(-1, 1, 2)
    h = obs
    for i, (w, b) in enumerate(zip(actor.weights, actor.biases)):
        h = w @ h + b
        h = np.tanh(h) if i < len(actor.weights) - 1 else h
    assert np.allclose(actor.mean(obs), h, rtol=0, atol=1e-12)
    m = float(np.clip(h[0], -1, 1))
    assert actor.act(*obs) == pytest.approx(-10 + (m + 1) * 10)
    raw = MlpActor(actor.weights, actor.biases, [-10.0], [10.0], squash=False)
    assert raw.act(*obs) == pytest.approx(float(np.clip(h[0], -10, 10)))


@pytest.mark.parametrize("genome, words", [
    ([2.0], "at least 3"),
    ([9.0, 2, 1, 1, 1], "layer count"),
    ([1.0, 2, 0, 1], "sizes"),
    ([1.0, 2, 1, 0.5, 0, 0, 0, -1, 1], "squash flag"),
    ([1.0, 2, 1, 1, 0, 0, 0, -1], "must have"),
    ([1.0, 2, 1, 1, 0, 0, 0, 1, -1], "low < high"),
])
def test_a_bad_mlp_genome_is_refused_by_name(genome, words):
    with pytest.raises(ValueError, match=words):
        MlpActor.from_genome(np.array(genome, dtype=float))


def test_an_mlp_refuses_an_observation_of_the_wrong_size():
    actor = random_mlp(np.random.default_rng(2), [13, 4, 6], -np.ones(6), np.ones(6))
    with pytest.raises(ValueError, match="takes 13 observation values, got 2"):
        actor.act(0.1, 0.2)


def mlp_policy(env, sizes, seed=3) -> dict:
    """A policy dict of two random MLPs for ``env`` (a BipedWalkEnv)."""
    from biped_marl.workers.evaluation.controllers import reference_critic

    rng = np.random.default_rng(seed)
    genomes = {}
    for a in AGENTS:
        space = env.action_space(a)
        n_in = env.observation_space(a).shape[0]
        genomes[a] = random_mlp(rng, [n_in, *sizes, space.shape[0]], space.low,
                                space.high).genome()
    critic = reference_critic()
    return {"actor_kind": "mlp", "agents": {a: {"genome": genomes[a]} for a in AGENTS},
            "critics": {a: critic for a in AGENTS}}


def full_env_dict(max_walk_time_s=2.0) -> dict:
    from biped_marl.tasks import PRESETS

    return {"feedback": "fuzzy", "disturbances": PRESETS["default"].to_dict(),
            "control_hz": 60, "max_walk_time_s": max_walk_time_s, "obs_mode": "full",
            "action_mode": "joints"}


def test_a_full_observation_mlp_walks_through_the_evaluator_and_keeps_its_interface(tmp_path):
    from biped_marl.env import BipedWalkEnv
    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.evaluation.controllers import by_interface, controller_policy
    from biped_marl.workers.evaluation.held_out import evaluate_policy, summarise
    from biped_marl.workers.pool.envs import env_config_from_dict
    from biped_marl.workers.pool.ray_pool import InProcessPool

    env_dict = full_env_dict()
    env = BipedWalkEnv(env_config_from_dict(env_dict))
    assert (env.config.obs_mode, env.config.action_mode) == ("full", "joints")
    artifacts.write_policy(tmp_path / "policy.json", {**mlp_policy(env, [8]), "env": env_dict})
    task = {k: v for k, v in env_dict.items() if k not in ("obs_mode", "action_mode")}
    label, policy = controller_policy(str(tmp_path), task)
    assert policy["env"]["obs_mode"] == "full" and policy["env"]["action_mode"] == "joints"
    groups = by_interface([("linear", {"env": task}), (label, policy), ("expert", {"env": task})])
    assert [[name for name, _ in members] for _, members in groups] == [
        ["linear", "expert"], [label]]
    with InProcessPool(policy["env"]) as pool:
        rows = evaluate_policy(pool, policy, 0, 2, 2.0)
        again = evaluate_policy(pool, policy, 0, 2, 2.0)
    assert len(rows) == 2 and all(r["steps"] > 0 for r in rows)
    assert [r["walk_time_s"] for r in rows] == [r["walk_time_s"] for r in again]
    summary = summarise("mlp", rows, policy)
    assert math.isnan(summary["gain1_x"]) and summary["seeds"] == 2


def test_gafrl_eval_records_a_full_observation_mlp_as_it_walks(tmp_path):
    """``gafrl-eval --record`` drives each actor with its whole observation, as the
    evaluator does: a joints-action MLP walks in the GIF too."""
    from PIL import Image

    from biped_marl.env import BipedWalkEnv
    from biped_marl.workers.cli import eval_main
    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.pool.envs import env_config_from_dict

    env_dict = full_env_dict(max_walk_time_s=1.0)
    env = BipedWalkEnv(env_config_from_dict(env_dict))
    run = tmp_path / "run"
    run.mkdir()
    artifacts.write_policy(run / "policy.json", {**mlp_policy(env, [8]), "env": env_dict})
    gif = tmp_path / "walk.gif"
    rows = eval_main(["--policy", str(run), "--seeds", "1", "--max-walk-time-s", "1",
                      "--out", str(tmp_path / "eval"), "--record", str(gif),
                      "--record-seconds", "0.5"])
    assert len(rows) == 1 and rows[0]["steps"] > 0
    with Image.open(gif) as image:
        assert image.n_frames == 1 + 30 // 4  # 0.5 s at 60 Hz, a frame every 4 steps


def test_an_outside_run_folder_is_walked_and_joins_the_learning_report(tmp_path):
    from biped_marl.env import BipedWalkEnv
    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.pool.envs import env_config_from_dict
    from biped_marl.workers.reporting.learning_report import load_curves
    from biped_marl.workers.reporting.outside_runs import evaluate_snapshots

    env_dict = {**full_env_dict(), "obs_mode": "paper", "action_mode": "swing"}
    env = BipedWalkEnv(env_config_from_dict(env_dict))
    run = tmp_path / "runs" / "mlp-seed0"
    (run / "snapshots").mkdir(parents=True)
    index = []
    for k, point in enumerate((0.0, 100.0)):
        policy = {**mlp_policy(env, [4], seed=k), "env": env_dict}
        artifacts.write_policy(run / "snapshots" / f"p{k}.json", policy)
        index.append({"point_s": point, "iteration": k, "sim_seconds": point + k,
                      "file": f"p{k}.json"})
    (run / "policy.json").write_bytes((run / "snapshots" / "p1.json").read_bytes())
    (run / "snapshots" / "index.json").write_text(json.dumps(index))
    (run / "run.json").write_text(json.dumps({"learner": "mlp", "run": {"seed": 0}}))
    out = evaluate_snapshots(run, workers=None, reference_cache=tmp_path / "refs",
                             held_out_seeds=3, max_walk_s=2.0, in_process=True)
    curve = (run / "curve.csv").read_text().splitlines()
    assert len(curve) == 3 and curve[1].startswith("0,0,0,")
    assert [c["controller"] for c in out["controllers"]] == ["champion", "expert", "linear"]
    assert json.loads((run / "run.json").read_text())["reference_cache"] == "../../refs"
    curves = load_curves(tmp_path / "runs")
    assert list(curves["agent"].unique()) == ["mlp"] and list(curves["seed"]) == [0, 0]


def test_a_folder_that_is_no_outside_run_is_refused(tmp_path):
    from biped_marl.workers.reporting.outside_runs import read_outside_run

    (tmp_path / "run.json").write_text("{}")
    with pytest.raises(ValueError, match="not an outside learner's run folder"):
        read_outside_run(tmp_path)


HAS_RL = all(importlib.util.find_spec(m) is not None for m in ("torch", "ray.rllib"))


RL_SKIP = pytest.mark.skipif(not HAS_RL, reason='needs the rl extra: pip install ".[rl]", '
                             'then pytest tests/test_outside_learners.py -m slow')


def ppo_command(out: Path, budget: float) -> list[str]:
    return [sys.executable, str(REPO / "benchmarks" / "ppo_baseline.py"), "--seed", "0",
            "--sim-seconds", str(budget), "--train-batch", "600", "--minibatch", "200",
            "--epochs", "1", "--env-runners", "1", "--hidden", "16", "--quiet",
            "--out", str(out)]


@pytest.mark.slow
@pytest.mark.ray
@RL_SKIP
def test_ppo_trains_exports_and_its_policy_walks_through_the_evaluator(tmp_path):
    from biped_marl.workers.evaluation.controllers import controller_policy
    from biped_marl.workers.evaluation.held_out import evaluate_policy
    from biped_marl.workers.pool.ray_pool import InProcessPool

    out = tmp_path / "ppo"
    subprocess.run(ppo_command(out, 40), check=True, cwd=tmp_path, timeout=900)
    progress = (out / "progress.csv").read_text().splitlines()
    assert len(progress) == 1 + 4 and (out / "policy.json").exists()  # 4 batches of 10 s
    assert not list(out.rglob("*.pkl"))
    index = json.loads((out / "snapshots" / "index.json").read_text())
    assert [e["point_s"] for e in index] == [0, 40] and index[-1]["iteration"] == 4
    env = json.loads((out / "policy.json").read_text())["env"]
    _, policy = controller_policy(str(out), env)
    with InProcessPool(policy["env"]) as pool:
        rows = evaluate_policy(pool, policy, 0, 1, 5.0)
    assert rows[0]["steps"] > 0
    other = subprocess.run(ppo_command(out, 60) + ["--resume"], cwd=tmp_path, timeout=900,
                           capture_output=True, text=True)
    assert other.returncode != 0 and "other settings" in other.stderr


@pytest.mark.slow
@pytest.mark.ray
@RL_SKIP
def test_a_killed_ppo_run_resumes_where_its_state_was_saved(tmp_path):
    import time

    out = tmp_path / "ppo"
    process = subprocess.Popen(ppo_command(out, 60), cwd=tmp_path, start_new_session=True)
    deadline = time.monotonic() + 600
    state = out / "state" / "state.json"
    while time.monotonic() < deadline and process.poll() is None:
        if state.exists() and json.loads(state.read_text())["progress"]["iteration"] >= 2:
            break
        time.sleep(0.2)
    import os
    import signal

    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    saved = json.loads(state.read_text())["progress"]["iteration"]
    assert 2 <= saved < 6, "the run ended before it could be killed"
    subprocess.run(ppo_command(out, 60) + ["--resume"], check=True, cwd=tmp_path, timeout=900)
    import pandas as pd

    progress = pd.read_csv(out / "progress.csv")
    assert list(progress["iteration"]) == [1, 2, 3, 4, 5, 6]
    assert list(progress["sim_seconds"]) == [10.0 * k for k in range(1, 7)]
    assert json.loads((out / "snapshots" / "index.json").read_text())[-1]["point_s"] == 60


def test_the_hip_strategy_adds_what_the_flywheel_model_gives():
    from biped_marl.workers.evaluation.pushes import capture_point_bound, hip_strategy_gain

    z = 0.53
    omega = math.sqrt(9.81 / z)
    assert hip_strategy_gain(z, 0.0, 80.0, 7.0) == 0.0
    small, large = (hip_strategy_gain(z, math.radians(d), 80.0, 7.0) for d in (10, 40))
    assert 0 < small < large < capture_point_bound(z)["x"]
    # no speed limit: τ for T, then −τ for T, T = √(θ·J/τ): m·ω·τ/(m·g)·(1 − e^{−ωT})²
    inertia = 6.0 * ((0.2 ** 2 + 0.2 ** 2) / 12 + 0.1 ** 2)
    t = math.sqrt(math.radians(10) * inertia / 80.0)
    expected = omega * 80.0 / 9.81 * (1 - math.exp(-omega * t)) ** 2
    assert hip_strategy_gain(z, math.radians(10), 80.0, 1e9) == pytest.approx(expected, rel=1e-9)
    with pytest.raises(ValueError, match="plane"):
        hip_strategy_gain(z, 0.1, 80.0, 7.0, plane="z")
