"""The gait synthesizer: desired ZMP, LIPM plan, IK, and the nominal walk in pybullet."""

import numpy as np
import pybullet as pb

from biped_marl.disturbances import NO_DISTURBANCES, sample_episode
from biped_marl.gait import GRAVITY_M_S2, GaitConfig, swing_joint_targets
from biped_marl.kinematics import leg_fk, leg_ik
from biped_marl.robot import BipedRobot, PhysicsConfig, urdf_path


def test_desired_zmp_runs_heel_centre_toe_without_jumps(plan):
    cfg = GaitConfig()
    z, t = plan.zmp_desired_m, plan.time_s
    steps = np.abs(np.diff(z, axis=0)).max(axis=0)
    fastest = max(2 * cfg.heel_toe_m / cfg.single_support_s,
                  cfg.foot_spacing_m / cfg.double_support_s,
                  cfg.foot_spacing_m / 2 / cfg.start_shift_s)
    assert np.all(steps <= fastest * plan.dt_s * 1.01), "the desired ZMP jumps"
    # the third step's single support: stance foot k-1 = 2 (right, x = 2 L)
    start = cfg.first_step_s + 2 * cfg.step_period_s
    ss = (t >= start) & (t < start + cfg.single_support_s)
    x = z[ss, 0] - 2 * cfg.step_length_m
    assert np.isclose(x[0], -cfg.heel_toe_m, atol=1e-3)       # heel
    assert np.isclose(x[len(x) // 2], 0.0, atol=2e-3)          # centre
    assert np.isclose(x[-1], cfg.heel_toe_m, atol=2e-3)        # toe
    assert np.all(np.diff(x) > 0)
    assert np.allclose(z[ss, 1], -cfg.foot_spacing_m / 2)


def test_lipm_com_realises_the_desired_zmp(plan):
    c = plan.com_m[:, :2]
    acc = np.gradient(np.gradient(c, axis=0), axis=0) / plan.dt_s ** 2
    zmp = c - plan.com_height_m / GRAVITY_M_S2 * acc
    settled = int(0.1 / plan.dt_s)  # after the first 0.1 s of start-up transient
    assert np.abs(zmp[settled:-5] - plan.zmp_desired_m[settled:-5]).max() < 0.006


def test_ik_round_trips_through_numpy_fk():
    rng = np.random.default_rng(0)
    targets = np.column_stack([rng.uniform(-0.15, 0.15, 200), rng.uniform(-0.08, 0.08, 200),
                               rng.uniform(-0.60, -0.45, 200)])
    q = leg_ik(targets)
    _, ankle, foot = leg_fk(q)
    assert np.allclose(ankle, targets, atol=1e-9)
    assert np.allclose(foot, np.eye(3), atol=1e-9)  # soles stay flat


def test_ik_round_trips_through_pybullet():
    c = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf_path()), [0, 0, 1.0], useFixedBase=True,
                           physicsClientId=c)
        names = {pb.getJointInfo(body, j, physicsClientId=c)[1].decode(): j
                 for j in range(pb.getNumJoints(body, physicsClientId=c))}
        target = np.array([0.07, 0.03, -0.55])
        q = leg_ik(target)
        for value, joint in zip(q, ["left_" + j for j in
                                    ("hip_roll", "hip_pitch", "knee", "ankle_pitch",
                                     "ankle_roll")]):
            pb.resetJointState(body, names[joint], float(value), physicsClientId=c)
        hip = np.array(pb.getLinkState(body, names["left_hip_pitch"], physicsClientId=c)[4])
        ankle_state = pb.getLinkState(body, names["left_ankle_roll"], physicsClientId=c)
        ankle, orn = np.array(ankle_state[4]), ankle_state[5]
    finally:
        pb.disconnect(c)
    assert np.allclose(ankle - hip, target, atol=1e-6)
    assert np.allclose(pb.getEulerFromQuaternion(orn), 0.0, atol=1e-6)


def test_swing_corrections_use_only_their_plane_joints(plan):
    i = 600
    base = swing_joint_targets(plan, i, 0.0, 0.0)
    assert np.allclose(base, plan.joints_rad[i])
    qx = swing_joint_targets(plan, i, 5.0, 0.0)
    qy = swing_joint_targets(plan, i, 0.0, 5.0)
    sagittal, frontal = [1, 2, 3], [0, 4]
    assert np.allclose(qx[:, frontal], base[:, frontal])
    assert not np.allclose(qx[:, sagittal], base[:, sagittal])
    assert np.allclose(qy[:, sagittal], base[:, sagittal])
    assert np.allclose(qy[:, 0] - base[:, 0], np.radians(5.0))
    # positive θx moves the trunk backward: ankles end up further ahead of the hips
    for leg in range(2):
        _, ankle0, _ = leg_fk(base[leg])
        _, ankle1, _ = leg_fk(qx[leg])
        assert np.isclose(ankle1[0] - ankle0[0], plan.swing_lever_m * np.sin(np.radians(5)),
                          atol=1e-6)
        assert np.isclose(ankle1[2], ankle0[2], atol=1e-6)


def _walk(plan, seconds, substeps=4, physics=None):
    robot = BipedRobot() if physics is None else BipedRobot(physics=physics)
    episode = sample_episode(NO_DISTURBANCES, np.random.default_rng(0), seconds)
    robot.load(episode, plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    trajectory = []
    try:
        for k in range(int(seconds * 240 / substeps)):
            robot.set_joint_targets(plan.joints_rad[(k + 1) * substeps])
            robot.step(substeps)
            reading = robot.read(with_joints=True)
            assert not robot.fallen(reading)
            trajectory.append(reading.joint_angles_rad.copy())
        return robot.read(), np.array(trajectory)
    finally:
        robot.close()


def test_nominal_gait_advances_the_planned_distance(plan):
    """Open loop on stiff servos: the plan itself is dynamically consistent.

    (With the default compliant servos the open-loop gait falls: that is the task.)
    """
    seconds = 10.0
    reading, _ = _walk(plan, seconds, physics=PhysicsConfig(position_gain=0.3))
    index = int(seconds * 240)
    planned = plan.trunk_m[index, 0] - plan.trunk_m[0, 0]
    walked = reading.trunk_m[0] - plan.trunk_m[0, 0]
    assert planned > 1.0
    assert abs(walked - planned) <= 0.1 * planned
    assert abs(np.degrees(reading.trunk_rpy_rad[2])) < 3.0  # the pads' torsional friction


def test_balanced_walk_through_the_env_advances_the_planned_distance():
    from biped_marl import biped_walk_v1
    env = biped_walk_v1.parallel_env(max_walk_time_s=15.0, disturbances=NO_DISTURBANCES)
    obs, _ = env.reset(seed=0)
    while env.agents:
        obs, _, _, _, infos = env.step({a: np.array([-3.0 * o[0] - 1.0 * o[1]], np.float32)
                                        for a, o in obs.items()})
    env.close()
    info = infos["agent_x"]
    assert not info["fell"] and info["planned_distance_m"] > 1.5
    assert abs(info["distance_m"] - info["planned_distance_m"]) <= 0.1 * info["planned_distance_m"]


def test_fresh_reset_gives_bit_identical_joint_trajectories(plan):
    stiff = PhysicsConfig(position_gain=0.3)
    _, first = _walk(plan, 2.0, physics=stiff)
    _, second = _walk(plan, 2.0, physics=stiff)
    assert first.shape == second.shape and np.array_equal(first, second)
