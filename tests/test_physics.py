"""Physics sanity of the robot model: mass, size, sensors and contact forces."""

import numpy as np
import pybullet as pb
import pytest

from biped_marl.geometry import DEFAULT_GEOMETRY, LEG_JOINTS
from biped_marl.robot import BipedRobot, urdf_path
from biped_marl.zmp import (LOADED_THRESHOLD_N, capture_point, centre_of_pressure, foot_extents,
                            support_extents, support_feet, support_polygon)


def _load_fixed(client, base_z=1.0):
    return pb.loadURDF(str(urdf_path()), [0, 0, base_z], useFixedBase=True,
                       flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)


def test_shipped_urdf_matches_builder():
    import importlib.util
    from pathlib import Path
    builder = Path(__file__).resolve().parent.parent / "urdf" / "build_urdf.py"
    spec = importlib.util.spec_from_file_location("build_urdf", builder)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    expected = module.build_urdf()
    assert (builder.parent / "biped.urdf").read_text() == expected, \
        "urdf/biped.urdf is stale: run python urdf/build_urdf.py"
    assert urdf_path().read_text() == expected  # the file the package loads


def test_total_mass_is_12_kg_within_2_percent():
    c = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf_path()), [0, 0, 1.0], flags=pb.URDF_USE_INERTIA_FROM_FILE,
                           physicsClientId=c)
        mass = pb.getDynamicsInfo(body, -1, physicsClientId=c)[0] + sum(
            pb.getDynamicsInfo(body, j, physicsClientId=c)[0]
            for j in range(pb.getNumJoints(body, physicsClientId=c)))
    finally:
        pb.disconnect(c)
    assert abs(mass - 12.0) <= 0.02 * 12.0


def test_joint_layout_and_limits_are_plausible():
    c = pb.connect(pb.DIRECT)
    try:
        body = _load_fixed(c)
        revolute = {}
        for j in range(pb.getNumJoints(body, physicsClientId=c)):
            info = pb.getJointInfo(body, j, physicsClientId=c)
            if info[2] == pb.JOINT_REVOLUTE:
                revolute[info[1].decode()] = info
    finally:
        pb.disconnect(c)
    expected = {f"{s}_{j}" for s in ("left", "right") for j in LEG_JOINTS}
    assert set(revolute) == expected  # 5 DOF per leg, no hip yaw
    for name, info in revolute.items():
        axis = np.array(info[13])
        want = [1, 0, 0] if "roll" in name else [0, 1, 0]
        assert np.allclose(axis, want), f"{name} turns about {axis}"
        assert 0 < info[10] <= 100 and 0 < info[11] <= 20  # N·m and rad/s of a servo
        assert info[8] < info[9]


def test_inertias_follow_from_box_geometry():
    c = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf_path()), [0, 0, 1.0], flags=pb.URDF_USE_INERTIA_FROM_FILE,
                           physicsClientId=c)
        mass, _, inertia = pb.getDynamicsInfo(body, -1, physicsClientId=c)[:3]
    finally:
        pb.disconnect(c)
    x, y, z = DEFAULT_GEOMETRY.trunk_size_m
    assert np.allclose(inertia, [mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12,
                                 mass * (x * x + y * y) / 12], rtol=1e-4)


def test_hip_height_with_straight_legs_is_070():
    robot = BipedRobot()
    try:
        c = robot.client
        body = pb.loadURDF(str(urdf_path()), [0, 0, 0.8005], physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c),
                                   physicsClientId=c)
        joints = [j for j in range(pb.getNumJoints(body, physicsClientId=c))
                  if pb.getJointInfo(body, j, physicsClientId=c)[2] == pb.JOINT_REVOLUTE]
        pb.setJointMotorControlArray(body, joints, pb.POSITION_CONTROL, [0.0] * len(joints),
                                     forces=[40.0] * len(joints), physicsClientId=c)
        for _ in range(480):
            pb.stepSimulation(physicsClientId=c)
        assert pb.getContactPoints(body, plane, physicsClientId=c)
        hip = pb.getLinkState(body, joints[1], physicsClientId=c)[4]  # left hip pitch frame
    finally:
        robot.close()
    assert abs(hip[2] - 0.70) <= 0.02


def test_sensors_sum_to_weight_at_rest(standing_robot):
    reading = standing_robot.read()
    weight = standing_robot.total_mass_kg * 9.81
    assert reading.foot_forces_n.shape == (8,)
    assert np.all(reading.foot_forces_n > 0), "every pad is loaded when standing"
    assert abs(reading.foot_forces_n.sum() - weight) <= 0.03 * weight


def test_sensor_cop_equals_contact_point_cop(standing_robot):
    reading = standing_robot.read()
    sensor_cop = centre_of_pressure(reading.foot_forces_n, reading.sensor_xy_m)
    contacts = standing_robot.contact_points()
    forces = np.array([cp[9] for cp in contacts])
    points = np.array([cp[6][:2] for cp in contacts])
    contact_cop = forces @ points / forces.sum()
    assert np.allclose(sensor_cop, contact_cop, atol=1e-3)


def test_support_area_is_hull_of_loaded_sensors(standing_robot):
    reading = standing_robot.read()
    hull = support_polygon(reading.foot_forces_n, reading.sensor_xy_m)
    extents = support_extents(reading.foot_forces_n, reading.sensor_xy_m)
    assert 3 <= len(hull) <= 8
    loaded = reading.sensor_xy_m[reading.foot_forces_n > LOADED_THRESHOLD_N]
    for k in range(len(hull)):  # every loaded sensor lies inside the counter-clockwise hull
        a, b = hull[k], hull[(k + 1) % len(hull)]
        cross = (b[0] - a[0]) * (loaded[:, 1] - a[1]) - (b[1] - a[1]) * (loaded[:, 0] - a[0])
        assert np.all(cross >= -1e-9)
    assert np.isclose(hull[:, 0].min(), extents[0]) and np.isclose(hull[:, 1].max(), extents[3])
    unloaded = np.zeros(8)
    assert np.all(np.isnan(support_extents(unloaded, reading.sensor_xy_m)))


def test_the_capture_point_of_a_standing_robot_lies_over_its_feet(standing_robot):
    reading = standing_robot.read()
    xi = capture_point(reading.com_m, reading.com_velocity_m_s)
    points = reading.sensor_xy_m.tolist()
    (x_left, x_right), (y_left, y_right) = foot_extents(points)
    assert y_right[1] < xi[1] < y_left[0]  # between the feet, the left foot at +y
    assert min(x_left[0], x_right[0]) < xi[0] < max(x_left[1], x_right[1])
    assert support_feet(reading.foot_forces_n.tolist()) == (True, True)
    assert support_feet([LOADED_THRESHOLD_N] * 4 + [LOADED_THRESHOLD_N + 1] + [0.0] * 3) \
        == (False, True)  # a foot is in support when one of its sensors is loaded


def test_the_capture_point_runs_ahead_of_a_moving_com_by_its_velocity_over_omega():
    omega = np.sqrt(9.81 / 0.5)
    assert capture_point((0.1, -0.02, 0.5), (0.4, 0.2, 0.0)) == \
        pytest.approx((0.1 + 0.4 / omega, -0.02 + 0.2 / omega))
    assert all(np.isnan(capture_point((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))))
