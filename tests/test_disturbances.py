"""Disturbances: seeded draws, validation, and that each one really acts on the robot."""

import math

import numpy as np
import pybullet as pb
import pytest

from biped_marl.disturbances import DisturbanceConfig, sample_episode
from biped_marl.gait import GaitConfig, plan_gait
from biped_marl.robot import BipedRobot
from biped_marl.tasks import DEFAULT_DISTURBANCES, PRESETS


def test_draws_are_seeded_and_inside_their_ranges():
    a = sample_episode(DEFAULT_DISTURBANCES, np.random.default_rng(5), 120.0)
    b = sample_episode(DEFAULT_DISTURBANCES, np.random.default_rng(5), 120.0)
    c = sample_episode(DEFAULT_DISTURBANCES, np.random.default_rng(6), 120.0)
    assert a == b and a != c
    cfg = DEFAULT_DISTURBANCES
    assert cfg.payload_mass_kg[0] <= a.payload_mass_kg <= cfg.payload_mass_kg[1]
    assert cfg.foot_friction[0] <= a.foot_friction <= cfg.foot_friction[1]
    times = [p.start_s for p in a.pushes]
    assert times[0] >= cfg.push_first_s[0] and all(np.diff(times) >= cfg.push_interval_s[0])
    for push in a.pushes:
        impulse = math.hypot(push.force_x_n, push.force_y_n) * push.duration_s
        assert cfg.push_impulse_ns[0] - 1e-9 <= impulse <= cfg.push_impulse_ns[1] + 1e-9


@pytest.mark.parametrize("kwargs, match", [
    ({"push_impulse_ns": (2.0, 1.0)}, "low > high"),
    ({"payload_mass_kg": (-1.0, 0.0)}, "payload_mass_kg"),
    ({"slope_pitch_deg": (0.0, math.inf)}, "finite"),
    ({"force_noise_n": -1.0}, "force_noise_n"),
])
def test_invalid_disturbances_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DisturbanceConfig(**kwargs)


def test_from_dict_round_trip_and_unknown_keys():
    for preset in PRESETS.values():
        assert DisturbanceConfig.from_dict(preset.to_dict()) == preset
    with pytest.raises(ValueError, match="wind"):
        DisturbanceConfig.from_dict({"wind_n": 3.0})


def _robot(config: DisturbanceConfig, seconds: float = 0.5):
    plan = plan_gait(GaitConfig(), 15.0, 1 / 240)
    episode = sample_episode(config, np.random.default_rng(0), 10.0)
    robot = BipedRobot()
    robot.load(episode, plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    robot.step(int(seconds * 240))
    return robot, episode


def test_payload_friction_and_mass_mismatch_act_on_the_robot():
    robot, _ = _robot(DisturbanceConfig(payload_mass_kg=(1.0, 1.0), payload_offset_y_m=(0.05, 0.05),
                                        trunk_mass_scale=(1.1, 1.1), foot_friction=(0.5, 0.5)))
    try:
        reading = robot.read()
        assert robot.total_mass_kg == pytest.approx(12.0 + 0.6 + 1.0)
        assert abs(reading.foot_forces_n.sum() - robot.total_mass_kg * 9.81) < 0.03 * 130
        assert reading.com_m[1] > 0.002  # the payload sits 5 cm to the left
        friction = pb.getDynamicsInfo(robot.body, robot.pad_links[0],
                                      physicsClientId=robot.client)[1]
        assert friction == pytest.approx(0.5)
    finally:
        robot.close()


def test_force_noise_and_slope():
    quiet, _ = _robot(DisturbanceConfig())
    noisy, _ = _robot(DisturbanceConfig(force_noise_n=3.0))
    try:
        diff = noisy.read().foot_forces_n - quiet.read().foot_forces_n
        assert 0.5 < np.std(diff) < 10
    finally:
        quiet.close()
        noisy.close()
    episode = sample_episode(DisturbanceConfig(slope_pitch_deg=(5.0, 5.0)),
                             np.random.default_rng(0), 1.0)
    gx, _, gz = episode.gravity_m_s2()
    assert gx < 0 and math.degrees(math.atan2(-gx, -gz)) == pytest.approx(5.0)


def test_a_push_changes_the_trunk_momentum_by_its_impulse():
    push = DisturbanceConfig(push_first_s=(0.5, 0.5), push_interval_s=(100.0, 100.0),
                             push_impulse_ns=(4.0, 4.0), push_direction_deg=(90.0, 90.0))
    robot, episode = _robot(push, seconds=0.5)
    try:
        before = robot.read().com_velocity_m_s
        robot.step(int(0.1 * 240))  # exactly the push
        after = robot.read().com_velocity_m_s
    finally:
        robot.close()
    gained = (after[1] - before[1]) * robot.total_mass_kg
    assert episode.pushes[0].force_y_n > 0
    assert 1.5 < gained <= 4.0 + 0.5  # N·s, less what the feet's friction takes back


@pytest.mark.parametrize("kwargs, match", [
    ({"trunk_mass_scale": (0.0, 1.0)}, "trunk_mass_scale must be > 0"),
    ({"slope_pitch_deg": (180.0, 180.0)}, "slope_pitch_deg must lie within"),
    ({"slope_roll_deg": (-20.0, 0.0)}, "slope_roll_deg must lie within"),
    ({"payload_mass_kg": (0.0, 1e30)}, "at most 12 kg"),
    ({"payload_offset_y_m": (-1.0, 0.0)}, "payload offsets"),
])
def test_physically_absurd_disturbances_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DisturbanceConfig(**kwargs)


def test_each_physics_step_touches_only_the_active_pushes():
    cfg = DisturbanceConfig(push_first_s=(0.0, 0.0), push_interval_s=(0.01, 0.01),
                            push_impulse_ns=(0.1, 0.1), push_duration_s=0.1)
    episode = sample_episode(cfg, np.random.default_rng(0), 600.0)
    assert len(episode.pushes) > 50_000  # a push every 10 ms for 10 minutes
    plan = plan_gait(GaitConfig(), 3.0, 1 / 240)
    robot = BipedRobot()
    robot.load(episode, plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    widest = 0
    for _ in range(120):
        before = robot.time_s
        robot.step(1)
        widest = max(widest, len(robot._active_pushes))
        assert robot._next_push == sum(p.start_s <= before for p in episode.pushes[:200])
    robot.close()
    assert widest <= 11  # duration / interval + 1, whatever the push count


def test_a_trunk_thrown_upward_is_a_fall(standing_robot):
    from dataclasses import replace
    reading = standing_robot.read()
    assert not standing_robot.fallen(reading)
    x, y, z = reading.trunk_m
    assert standing_robot.fallen(replace(reading, trunk_m=(x, y, z + 0.31)))
    assert not standing_robot.fallen(replace(reading, trunk_m=(x, y, z + 0.2)))


def test_reset_options_draw_one_episode_from_other_ranges():
    from dataclasses import replace

    from biped_marl.env import BipedWalkEnv
    from biped_marl.tasks import DEFAULT_DISTURBANCES

    env = BipedWalkEnv()
    env.reset(seed=3)
    task_pushes = env.episode.pushes
    dense = replace(DEFAULT_DISTURBANCES, push_first_s=(0.5, 0.5), push_interval_s=(0.5, 0.5))
    env.reset(seed=3, options={"disturbances": dense.to_dict()})
    starts = [p.start_s for p in env.episode.pushes]
    assert starts[:3] == [0.5, 1.0, 1.5] and len(starts) > 2 * len(task_pushes)
    env.reset(seed=3)  # back to the config's ranges
    assert env.episode.pushes == task_pushes
    env.reset(seed=3, options={"other": 1})  # unknown keys are ignored (PettingZoo's test)
    assert env.episode.pushes == task_pushes
    with pytest.raises(ValueError, match="options must be a dict"):
        env.reset(seed=3, options=[1])
    with pytest.raises(ValueError, match="planner_com_height_scale"):
        env.reset(seed=3, options={"disturbances": replace(dense, planner_com_height_scale=1.1)})
    with pytest.raises(ValueError, match="DisturbanceConfig"):
        env.reset(seed=3, options={"disturbances": 5})
    env.close()
