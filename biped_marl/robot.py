"""The simulated biped in pybullet: loading, disturbances, servos and sensor reads.

Each :class:`BipedRobot` owns one pybullet client (DIRECT by default) and never touches the
global default client. Every episode starts from ``resetSimulation`` plus a fresh load, which
the pybullet maintainers state is fully deterministic (``resetJointState`` on a used world is
not; bullet3 issue #2442).

Physics constants (:class:`PhysicsConfig`): 240 Hz time step, 50 solver iterations,
deterministic overlapping pairs, position-controlled servos limited to the URDF's effort and
velocity. A slope is modelled by tilting gravity, which is the same physics as walking on an
inclined plane, seen in the plane's frame.

Force sensors: each foot has 4 pads (toe-left, toe-right, heel-left, heel-right), the only
parts of the foot that collide. A sensor reads the total contact normal force on its pad (N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pybullet as pb

from .disturbances import EpisodeDisturbances
from .geometry import (DEFAULT_GEOMETRY, JOINTS_PER_LEG, LEG_JOINTS, N_SENSORS, SENSOR_NAMES,
                       SIDES, BipedGeometry)

FALL_TRUNK_HEIGHT_M = 0.40
"""Below this trunk-centre height (m) the robot has fallen."""
FALL_TILT_DEG = 40.0
FALL_TRUNK_RISE_M = 0.3
"""A trunk this far above its standing height has been thrown: a fall too (m)."""
"""Past this trunk tilt from vertical (degrees) the robot has fallen."""


def urdf_path() -> Path:
    """Path of the shipped ``biped.urdf`` (works after a plain, non-editable install).

    Falls back to the source tree's ``urdf/`` when ``biped_marl`` is imported from a checkout
    that was not installed.
    """
    try:
        return Path(str(resources.files("biped_marl.urdf").joinpath("biped.urdf")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "urdf" / "biped.urdf"


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation constants."""

    physics_hz: int = 240
    """Physics steps per simulated second."""
    solver_iterations: int = 50
    """Constraint solver iterations per step."""
    position_gain: float = 0.02
    """pybullet POSITION_CONTROL position gain of every servo."""
    velocity_gain: float = 1.0
    """pybullet POSITION_CONTROL velocity gain of every servo."""
    pad_spinning_friction: float = 0.2
    """Torsional friction of the rubber sensor pads (pybullet ``spinningFriction``). Without
    it the contact solver lets the stance foot creep in yaw, turning the walk."""

    def __post_init__(self) -> None:
        if self.physics_hz < 60 or self.solver_iterations < 1:
            raise ValueError("PhysicsConfig: physics_hz must be >= 60 and solver_iterations "
                             f">= 1, got {self.physics_hz}, {self.solver_iterations}")

    @property
    def dt_s(self) -> float:
        """Physics time step (s)."""
        return 1.0 / self.physics_hz


@dataclass
class RobotReading:
    """What the robot measures at one control step (world frame, SI units)."""

    foot_forces_n: np.ndarray
    """(8,) sensor normal forces: left foot's 4 then right foot's, in SENSOR_NAMES order."""
    sensor_xy_m: np.ndarray
    """(8, 2) sensor positions."""
    com_m: tuple[float, float, float]
    """Whole-body CoM, payload included."""
    com_velocity_m_s: tuple[float, float, float]
    """Whole-body CoM velocity."""
    trunk_m: tuple[float, float, float]
    """Trunk centre."""
    trunk_rpy_rad: tuple[float, float, float]
    """Trunk roll, pitch, yaw."""
    trunk_rates_rad_s: tuple[float, float, float]
    """Trunk angular velocity."""
    non_foot_contact: bool
    """Some link other than the sole pads touches the ground."""
    joint_angles_rad: np.ndarray | None = None
    """(2, 5) joint angles, only when asked for."""
    joint_velocities_rad_s: np.ndarray | None = None
    """(2, 5) joint velocities, only when asked for."""


class BipedRobot:
    """One biped in its own pybullet client."""

    def __init__(self, geo: BipedGeometry = DEFAULT_GEOMETRY,
                 physics: PhysicsConfig = PhysicsConfig(), gui: bool = False) -> None:
        self.geo = geo
        self.physics = physics
        self.gui = gui
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("pybullet: could not connect a physics client")
        self.body = -1
        self.plane = -1
        self.payload = -1
        self._episode: EpisodeDisturbances | None = None
        self._rng: np.random.Generator | None = None
        self._pushes: tuple = ()
        self.time_s = 0.0
        self._steps = 0

    # ---------------------------------------------------------------- loading
    def load(self, episode: EpisodeDisturbances, trunk_m, joints_rad: np.ndarray,
             noise_rng: np.random.Generator) -> None:
        """Start a fresh world: ground, robot at ``trunk_m`` with ``joints_rad`` (2, 5)."""
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.physics.dt_s,
                                     numSolverIterations=self.physics.solver_iterations,
                                     deterministicOverlappingPairs=1, physicsClientId=c)
        pb.setGravity(*episode.gravity_m_s2(), physicsClientId=c)
        ground = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.plane = pb.createMultiBody(0, ground, physicsClientId=c)
        pb.changeDynamics(self.plane, -1, lateralFriction=1.0, physicsClientId=c)
        self.body = pb.loadURDF(str(urdf_path()), basePosition=list(trunk_m),
                                flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        self._index_links()
        trunk_mass = self.geo.trunk_mass_kg * episode.trunk_mass_scale
        pb.changeDynamics(self.body, -1, mass=trunk_mass, physicsClientId=c)
        for pad in self.pad_links:
            pb.changeDynamics(self.body, pad, lateralFriction=episode.foot_friction,
                              spinningFriction=self.physics.pad_spinning_friction,
                              physicsClientId=c)
        for q, joint in zip(np.asarray(joints_rad).reshape(-1), self.leg_joints):
            pb.resetJointState(self.body, joint, float(q), 0.0, physicsClientId=c)
        self.payload = -1
        if episode.payload_mass_kg > 0:
            self._attach_payload(episode, trunk_m)
        self.masses = [pb.getDynamicsInfo(self.body, -1, physicsClientId=c)[0]] + [
            pb.getDynamicsInfo(self.body, j, physicsClientId=c)[0] for j in self.all_links]
        self.total_mass_kg = float(sum(self.masses)) + max(episode.payload_mass_kg, 0.0)
        self._episode = episode
        self._rng = noise_rng
        self.time_s = 0.0
        self._steps = 0
        self._standing_z = float(trunk_m[2])
        self._pushes = tuple(sorted(episode.pushes, key=lambda p: p.start_s))  # stable
        self._next_push = 0  # the next push not yet started
        self._active_pushes: list = []
        self.set_joint_targets(joints_rad)

    def _index_links(self) -> None:
        c = self.client
        names = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=c)):
            info = pb.getJointInfo(self.body, j, physicsClientId=c)
            names[info[1].decode()] = j
            names["link:" + info[12].decode()] = j
        self.leg_joints = [names[f"{s}_{j}"] for s in SIDES for j in LEG_JOINTS]
        self.pad_links = [names[f"link:{s}_{n}_pad"] for s in SIDES for n in SENSOR_NAMES]
        self.all_links = list(range(pb.getNumJoints(self.body, physicsClientId=c)))
        self._pad_slot = {link: i for i, link in enumerate(self.pad_links)}
        self._efforts = [self.geo.limits[j].effort_nm for _ in SIDES for j in LEG_JOINTS]
        self._max_velocity = [self.geo.limits[j].velocity_rad_s for _ in SIDES
                              for j in LEG_JOINTS]
        self._position_gains = [self.physics.position_gain] * len(self.leg_joints)
        self._velocity_gains = [self.physics.velocity_gain] * len(self.leg_joints)

    def _attach_payload(self, episode: EpisodeDisturbances, trunk_m) -> None:
        c = self.client
        half = [0.04, 0.04, 0.02]
        visual = -1 if not self.gui else pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=half, rgbaColor=[0.8, 0.6, 0.1, 1], physicsClientId=c)
        offset = episode.payload_offset_m
        position = [trunk_m[0] + offset[0], trunk_m[1] + offset[1], trunk_m[2] + offset[2]]
        m = episode.payload_mass_kg
        inertia = [m * (half[1] ** 2 + half[2] ** 2) * 4 / 12,
                   m * (half[0] ** 2 + half[2] ** 2) * 4 / 12,
                   m * (half[0] ** 2 + half[1] ** 2) * 4 / 12]
        self.payload = pb.createMultiBody(baseMass=m, baseCollisionShapeIndex=-1,
                                          baseVisualShapeIndex=visual, basePosition=position,
                                          physicsClientId=c)
        pb.changeDynamics(self.payload, -1, localInertiaDiagonal=inertia, physicsClientId=c)
        cid = pb.createConstraint(self.body, -1, self.payload, -1, pb.JOINT_FIXED, [0, 0, 0],
                                  list(offset), [0, 0, 0], physicsClientId=c)
        pb.changeConstraint(cid, maxForce=1e4, physicsClientId=c)

    # ---------------------------------------------------------------- acting
    def set_joint_targets(self, joints_rad: np.ndarray,
                          velocities_rad_s: np.ndarray | None = None) -> None:
        """Send position targets (2, 5) in rad, and feed-forward velocities in rad/s."""
        q = np.asarray(joints_rad, dtype=float).reshape(-1)
        qd = [0.0] * 10 if velocities_rad_s is None else \
            np.asarray(velocities_rad_s, dtype=float).reshape(-1).tolist()
        pb.setJointMotorControlArray(
            self.body, self.leg_joints, pb.POSITION_CONTROL, targetPositions=q.tolist(),
            targetVelocities=qd,
            forces=self._efforts, positionGains=[self.physics.position_gain] * 10,
            velocityGains=[self.physics.velocity_gain] * 10, physicsClientId=self.client)

    def send_joint_targets(self, targets_rad: list[float], velocities_rad_s: list[float]) -> None:
        """:meth:`set_joint_targets` for flat lists of 10 floats (the env's per-step path)."""
        pb.setJointMotorControlArray(
            self.body, self.leg_joints, pb.POSITION_CONTROL, targetPositions=targets_rad,
            targetVelocities=velocities_rad_s, forces=self._efforts,
            positionGains=self._position_gains, velocityGains=self._velocity_gains,
            physicsClientId=self.client)

    def step(self, n_steps: int) -> None:
        """Advance the physics ``n_steps`` time steps, applying any scheduled push."""
        c, dt = self.client, self.physics.dt_s
        pushes = self._pushes
        for _ in range(n_steps):
            # O(1) per step: admit the pushes that have started, drop those that have ended,
            # and apply the active ones in schedule order
            t = self.time_s
            while self._next_push < len(pushes) and pushes[self._next_push].start_s <= t:
                self._active_pushes.append(pushes[self._next_push])
                self._next_push += 1
            if self._active_pushes:
                self._active_pushes = [p for p in self._active_pushes
                                       if t < p.start_s + p.duration_s]
            for push in self._active_pushes:
                # WORLD_FRAME takes the point of application in world coordinates:
                # push at the trunk's centre of mass, not at the world origin
                centre, _ = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
                pb.applyExternalForce(self.body, -1, [push.force_x_n, push.force_y_n, 0.0],
                                      centre, pb.WORLD_FRAME, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
            self._steps += 1
            self.time_s = self._steps * dt

    # ---------------------------------------------------------------- sensing
    def read(self, with_joints: bool = False) -> RobotReading:
        """Read the sensors and the body state after the last step."""
        c, body = self.client, self.body
        forces = [0.0] * N_SENSORS
        non_foot = False
        for contact in pb.getContactPoints(bodyA=body, bodyB=self.plane, physicsClientId=c):
            slot = self._pad_slot.get(contact[3])
            if slot is None:
                non_foot = True
            else:
                forces[slot] += contact[9]
        if self._episode is not None and self._episode.force_noise_n > 0:
            noise = self._rng.normal(0.0, self._episode.force_noise_n, N_SENSORS).tolist()
            forces = [max(f + n, 0.0) for f, n in zip(forces, noise)]  # as np.maximum
        states = pb.getLinkStates(body, self.all_links, computeLinkVelocity=1,
                                  physicsClientId=c)
        base_pos, base_orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
        base_lin, base_ang = pb.getBaseVelocity(body, physicsClientId=c)
        m = self.masses
        cx, cy, cz = m[0] * base_pos[0], m[0] * base_pos[1], m[0] * base_pos[2]
        vx, vy, vz = m[0] * base_lin[0], m[0] * base_lin[1], m[0] * base_lin[2]
        for mass, state in zip(m[1:], states):
            p, v = state[0], state[6]
            cx += mass * p[0]
            cy += mass * p[1]
            cz += mass * p[2]
            vx += mass * v[0]
            vy += mass * v[1]
            vz += mass * v[2]
        if self.payload >= 0:
            pm = self._episode.payload_mass_kg
            pp, _ = pb.getBasePositionAndOrientation(self.payload, physicsClientId=c)
            pv, _ = pb.getBaseVelocity(self.payload, physicsClientId=c)
            cx, cy, cz = cx + pm * pp[0], cy + pm * pp[1], cz + pm * pp[2]
            vx, vy, vz = vx + pm * pv[0], vy + pm * pv[1], vz + pm * pv[2]
        total = self.total_mass_kg
        sensor_xy = np.array([states[i][0][:2] for i in self.pad_links])
        reading = RobotReading(
            foot_forces_n=np.array(forces), sensor_xy_m=sensor_xy,
            com_m=(cx / total, cy / total, cz / total),
            com_velocity_m_s=(vx / total, vy / total, vz / total),
            trunk_m=tuple(base_pos), trunk_rpy_rad=pb.getEulerFromQuaternion(base_orn),
            trunk_rates_rad_s=tuple(base_ang), non_foot_contact=non_foot)
        if with_joints:
            js = pb.getJointStates(body, self.leg_joints, physicsClientId=c)
            shape = (len(SIDES), JOINTS_PER_LEG)
            reading.joint_angles_rad = np.array([s[0] for s in js]).reshape(shape)
            reading.joint_velocities_rad_s = np.array([s[1] for s in js]).reshape(shape)
        return reading

    def contact_points(self) -> list:
        """Raw pybullet contact points between the robot and the ground."""
        return pb.getContactPoints(bodyA=self.body, bodyB=self.plane, physicsClientId=self.client)

    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        """Offscreen RGB image (height, width, 3) uint8, camera following the trunk."""
        c = self.client
        pos, _ = pb.getBasePositionAndOrientation(self.body, physicsClientId=c)
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[pos[0], pos[1], 0.4], distance=1.6, yaw=60, pitch=-15,
            roll=0, upAxisIndex=2, physicsClientId=c)
        proj = pb.computeProjectionMatrixFOV(fov=60, aspect=width / height, nearVal=0.05,
                                             farVal=10.0, physicsClientId=c)
        _, _, rgba, _, _ = pb.getCameraImage(width, height, view, proj,
                                             renderer=pb.ER_TINY_RENDERER, physicsClientId=c)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def fallen(self, reading: RobotReading) -> bool:
        """Fall test: trunk too low, thrown up (FALL_TRUNK_RISE_M above standing) or tilted, a
        non-foot link on the ground, or a NaN state."""
        roll, pitch, _ = reading.trunk_rpy_rad
        z = reading.trunk_m[2]
        if not all(math.isfinite(v) for v in (*reading.com_m, z, roll, pitch)):
            return True
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch)))))
        return (z < FALL_TRUNK_HEIGHT_M or z > self._standing_z + FALL_TRUNK_RISE_M
                or tilt > FALL_TILT_DEG or reading.non_foot_contact)

    def close(self) -> None:
        """Disconnect this robot's pybullet client."""
        if self.client >= 0:
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass
            self.client = -1
