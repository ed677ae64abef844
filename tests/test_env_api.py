"""The PettingZoo contract of biped_walk_v1, and its errors."""

import pickle

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from biped_marl import biped_walk_v1
from biped_marl.disturbances import NO_DISTURBANCES
from biped_marl.env import AGENTS

INFO_KEYS = {"walk_time_s", "distance_m", "planned_distance_m", "zmp_m", "zmp_desired_m",
             "zmp_model_m", "support_m", "r_crisp", "r_fuzzy", "fell", "foot_forces_n",
             "capture_point_m", "feet_extent_m", "feet_in_support"}


@pytest.mark.parametrize("obs_mode", ["paper", "full"])
@pytest.mark.parametrize("action_mode", ["swing", "joints"])
@pytest.mark.parametrize("feedback", ["crisp", "fuzzy"])
def test_parallel_api(obs_mode, action_mode, feedback):
    env = biped_walk_v1.parallel_env(obs_mode=obs_mode, action_mode=action_mode,
                                     feedback=feedback, max_walk_time_s=2.0)
    parallel_api_test(env, num_cycles=200)
    env.close()


def test_aec_conversion_runs():
    aec = biped_walk_v1.env(max_walk_time_s=0.5)
    aec.reset(seed=0)
    for agent in aec.agent_iter(max_iter=20):
        obs, reward, term, trunc, info = aec.last()
        aec.step(None if term or trunc else aec.action_space(agent).sample() * 0)
    aec.close()


@pytest.mark.parametrize("obs_mode", ["paper", "full"])
def test_observations_lie_in_their_spaces(obs_mode):
    env = biped_walk_v1.parallel_env(obs_mode=obs_mode, max_walk_time_s=3.0)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    while env.agents:
        for a in AGENTS:
            assert env.observation_space(a).contains(obs[a]), (a, obs[a])
        obs, *_ = env.step({a: rng.uniform(-10, 10, env.action_space(a).shape)
                            .astype(np.float32) for a in env.agents})
    env.close()


def test_infos_carry_keys_with_units():
    env = biped_walk_v1.parallel_env(max_walk_time_s=1.0, disturbances=NO_DISTURBANCES)
    env.reset(seed=0)
    for _ in range(30):
        _, rewards, _, _, infos = env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    for a in AGENTS:
        info = infos[a]
        assert INFO_KEYS <= set(info)
        assert np.isclose(info["walk_time_s"], 0.5)
        assert info["foot_forces_n"].shape == (8,)
        assert abs(info["capture_point_m"] - info["zmp_m"]) < 0.3  # metres, near the feet
        assert len(info["feet_extent_m"]) == 2 and any(info["feet_in_support"])
        for low, high in info["feet_extent_m"]:
            assert 0 < high - low < 0.3  # a foot's sensors span it, in metres
        assert abs(info["foot_forces_n"].sum() - 12 * 9.81) < 60  # newtons, walking
        lo, hi = info["support_m"]
        assert lo <= hi and hi - lo < 0.5  # metres, not mm
        assert abs(info["zmp_m"] - info["zmp_desired_m"]) < 0.2
        assert info["r_crisp"] in (0.0, -1.0) and -1 <= info["r_fuzzy"] <= 1
        assert rewards[a] == info["r_crisp"]
    assert abs(infos["agent_x"]["planned_distance_m"]) < 0.05  # still in the start phase
    (left, right) = infos["agent_y"]["feet_extent_m"]
    assert left[0] > right[1]  # the left foot lies at +y, wholly beside the right
    env.close()


def test_state_in_state_space_and_render_shape():
    env = biped_walk_v1.parallel_env(render_mode="rgb_array", max_walk_time_s=1.0)
    env.reset(seed=1)
    assert env.state_space.contains(env.state())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # not a blank image
    env.close()


def test_pickle_round_trip_keeps_config():
    env = biped_walk_v1.parallel_env(feedback="fuzzy", max_walk_time_s=1.0)
    env.reset(seed=2)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config
    a, _ = env.reset(seed=5)
    b, _ = clone.reset(seed=5)
    for agent in AGENTS:
        assert np.array_equal(a[agent], b[agent])
    env.close()
    clone.close()


def test_two_envs_in_one_process_do_not_interfere():
    def run(env, steps):
        obs, _ = env.reset(seed=7)
        trace = []
        for _ in range(steps):
            obs, *_ = env.step({a: np.array([1.0], np.float32) for a in AGENTS})
            trace.append(obs["agent_x"].copy())
        return np.array(trace)
    solo = biped_walk_v1.parallel_env(max_walk_time_s=2.0)
    reference = run(solo, 60)
    solo.close()
    e1 = biped_walk_v1.parallel_env(max_walk_time_s=2.0)
    e2 = biped_walk_v1.parallel_env(max_walk_time_s=2.0)
    e1.reset(seed=7)
    e2.reset(seed=99)
    interleaved = []
    for _ in range(60):
        obs, *_ = e1.step({a: np.array([1.0], np.float32) for a in AGENTS})
        e2.step({a: np.array([-3.0], np.float32) for a in AGENTS})
        interleaved.append(obs["agent_x"].copy())
    assert e1.robot.client != e2.robot.client
    e1.close()
    e2.close()
    assert np.array_equal(reference, np.array(interleaved))


@pytest.mark.parametrize("bad, match", [
    ({"agent_x": np.array([np.nan], np.float32), "agent_y": np.zeros(1)}, "agent_x.*finite"),
    ({"agent_x": np.zeros(1), "agent_y": np.array([np.inf])}, "agent_y.*finite"),
    ({"agent_x": np.zeros(2), "agent_y": np.zeros(1)}, "agent_x.*shape"),
    ({"agent_x": np.zeros(1)}, "missing agent 'agent_y'"),
    ({"agent_x": np.zeros(1), "agent_y": np.zeros(1), "agent_z": np.zeros(1)}, "agent_z"),
    ({"agent_x": "left", "agent_y": np.zeros(1)}, "agent_x"),
])
def test_bad_actions_raise_clear_errors(bad, match):
    env = biped_walk_v1.parallel_env(max_walk_time_s=1.0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(bad)
    # nothing is lost: the episode goes on after the error
    env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    assert env.agents == list(AGENTS)
    env.close()


def test_step_after_end_raises_and_agents_empty():
    env = biped_walk_v1.parallel_env(max_walk_time_s=0.1)
    env.reset(seed=0)
    while env.agents:
        _, _, term, trunc, infos = env.step({a: np.zeros(1, np.float32) for a in env.agents})
    assert all(trunc.values()) and not any(term.values())
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    env.close()


def test_out_of_box_actions_are_clipped():
    env = biped_walk_v1.parallel_env(max_walk_time_s=0.5, disturbances=NO_DISTURBANCES)
    runs = []
    for value in (10.0, 50.0):
        env.reset(seed=4)
        for _ in range(10):
            obs, *_ = env.step({a: np.array([value], np.float32) for a in AGENTS})
        runs.append(obs["agent_x"])
    assert np.array_equal(runs[0], runs[1])
    env.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"obs_mode": "pixels"}, "obs_mode"), ({"feedback": "binary"}, "feedback"),
    ({"control_hz": 7}, "control_hz"), ({"control_hz": 48}, "control_hz"),
    ({"max_walk_time_s": -1.0}, "max_walk_time_s"), ({"render_mode": "ascii"}, "render_mode"),
    ({"swing_time_constant_s": float("nan")}, "swing_time_constant_s"),
    ({"disturbances": {"push_impulse_ns": (1, 2)}}, "DisturbanceConfig"),
])
def test_invalid_config_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        biped_walk_v1.parallel_env(**kwargs)


def test_unknown_agent_space_raises():
    env = biped_walk_v1.parallel_env(max_walk_time_s=1.0)
    with pytest.raises(ValueError, match="agent_q"):
        env.observation_space("agent_q")


def test_physics_blow_up_is_a_fall_not_a_crash():
    import pybullet as pb
    env = biped_walk_v1.parallel_env(max_walk_time_s=2.0)
    env.reset(seed=0)
    pb.resetBaseVelocity(env.robot.body, [float("nan")] * 3, [0.0] * 3,
                         physicsClientId=env.robot.client)
    obs, rewards, terms, truncs, infos = env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    assert all(terms.values()) and not any(truncs.values())
    assert env.agents == [] and infos["agent_x"]["fell"]
    for a in AGENTS:
        assert np.all(np.isfinite(obs[a])) and rewards[a] == -1.0
    env.close()


# --- the v1 contracts: PettingZoo's own test kit, seeding, side effects, shims, shapes ---
def test_pettingzoo_seed_and_state_tests_pass():
    from pettingzoo.test import parallel_seed_test, state_test
    parallel_seed_test(lambda: biped_walk_v1.parallel_env(max_walk_time_s=2.0))
    state_test(biped_walk_v1.env(max_walk_time_s=1.0),
               biped_walk_v1.parallel_env(max_walk_time_s=1.0), num_cycles=10)


def _walk_hash(env, steps=40):
    import hashlib
    h = hashlib.sha256()
    for _ in range(steps):
        obs, *_ = env.step({a: np.full(1, 2.0, np.float32) for a in AGENTS})
        h.update(obs["agent_x"].tobytes() + obs["agent_y"].tobytes())
    return h.hexdigest()


def test_seeded_reset_then_unseeded_reset_is_reproducible():
    env = biped_walk_v1.parallel_env(max_walk_time_s=3.0)
    runs = []
    for _ in range(2):
        env.reset(seed=8)
        first = _walk_hash(env)
        env.reset()  # unseeded: continues the seed's stream
        runs.append((first, _walk_hash(env)))
    env.close()
    assert runs[0] == runs[1]
    assert runs[0][0] != runs[0][1]  # the unseeded episode is a new one


def test_state_has_no_side_effects():
    env = biped_walk_v1.parallel_env(max_walk_time_s=3.0)  # default task: noisy sensors
    env.reset(seed=2)
    plain = _walk_hash(env)
    env.reset(seed=2)
    for _ in range(40):
        first = env.state()
        assert np.array_equal(first, env.state())
        env.step({a: np.full(1, 2.0, np.float32) for a in AGENTS})
    env.reset(seed=2)
    env.state()
    assert _walk_hash(env) == plain
    env.close()


def test_shims_are_the_ones_pettingzoo_ships():
    from pettingzoo import AECEnv, ParallelEnv
    from pettingzoo.utils.wrappers import OrderEnforcingWrapper
    raw = biped_walk_v1.raw_env(max_walk_time_s=0.5)
    wrapped = biped_walk_v1.env(max_walk_time_s=0.5)
    assert isinstance(raw, AECEnv) and not isinstance(raw, OrderEnforcingWrapper)
    assert isinstance(wrapped, OrderEnforcingWrapper)
    assert isinstance(biped_walk_v1.parallel_env(), ParallelEnv)
    with pytest.raises(ImportError, match="biped_walk_v1"):  # v0 named another behaviour
        from biped_marl import biped_walk_v0  # noqa: F401


def test_aec_form_survives_a_rejected_action():
    aec = biped_walk_v1.env(max_walk_time_s=1.0)
    aec.reset(seed=0)
    with pytest.raises(ValueError, match="agent_x.*finite"):
        aec.step(np.array([np.nan], np.float32))
    steps = 0
    for agent in aec.agent_iter(max_iter=10):
        obs, reward, term, trunc, info = aec.last()
        aec.step(None if term or trunc else np.zeros(1, np.float32))
        steps += 1
    assert steps == 10 and aec.agents


@pytest.mark.parametrize("action, match", [
    (np.zeros((1, 1)), r"shape \(1,\).*got shape \(1, 1\)"),
    (np.float32(1.0), r"got shape \(\)"),
    ("1.0", "dtype"),
    (np.array([1 + 2j]), "dtype complex"),
    (np.array([True]), "dtype bool"),
    (None, "agent_x is None"),
])
def test_actions_need_the_exact_shape_and_a_real_dtype(action, match):
    env = biped_walk_v1.parallel_env(max_walk_time_s=1.0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step({"agent_x": action, "agent_y": np.zeros(1, np.float32)})
    env.step({a: np.zeros(1, np.float32) for a in AGENTS})  # the episode goes on
    joints = biped_walk_v1.parallel_env(max_walk_time_s=1.0, action_mode="joints")
    joints.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        joints.step({"agent_x": np.zeros((6, 1)), "agent_y": np.zeros(4)})
    env.close()
    joints.close()


def test_step_before_reset_says_so():
    env = biped_walk_v1.parallel_env()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    with pytest.raises(RuntimeError, match="reset"):
        env.state()


def test_pettingzoo_render_test_in_rgb_array_mode():
    from pettingzoo.test import render_test

    def make(render_mode=None):
        # "human" opens pybullet's GUI window, which a headless machine has not got; its
        # branch of the kit only checks that render() returns None, as it does without a GUI
        return biped_walk_v1.env(max_walk_time_s=0.3,
                                 render_mode=None if render_mode == "human" else render_mode)
    render_test(make)
