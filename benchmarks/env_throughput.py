"""Env throughput against the raw physics floor of the same walk, measured in the same run.

1. The env at the default control_hz walks the default task with a linear balance law; every
   control step's joint targets are recorded.
2. Like-for-like floor: a fresh robot in the same episode replays those joint targets (and
   feed-forward velocities) with bare ``stepSimulation``, and no reads. The ratio env/floor
   is what the env adds: sensors, ZMPs, support area, filters, feedback, checks.
3. The env with control at every physics step (control_hz = physics_hz), for information.

Prints simulated seconds per wall second for each and the ratios. Run:
``python benchmarks/env_throughput.py [--sim-seconds 30]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as pb

from biped_marl.env import BipedWalkEnv, EnvConfig
from biped_marl.robot import PhysicsConfig


def env_walk(sim_seconds: float, control_hz: int, seed: int = 0) -> tuple[float, list]:
    """Simulated s per wall s of env.step with a linear law on one seed; and the joint
    targets (10 plain floats) of every control step."""
    env = BipedWalkEnv(control_hz=control_hz, max_walk_time_s=sim_seconds)
    obs, _ = env.reset(seed=seed)
    targets = []
    steps = 0
    start = time.perf_counter()
    while env.agents:
        actions = {a: np.array([-3.0 * obs[a][0] - 1.0 * obs[a][1]], np.float32)
                   for a in env.agents}
        obs, *_ = env.step(actions)
        targets.append(env._last_flat)
        steps += 1
    wall = time.perf_counter() - start
    env.close()
    return steps / control_hz / wall, targets


def replay_floor(targets: list, control_hz: int, seed: int = 0) -> float:
    """Simulated s per wall s of bare stepSimulation replaying the same walk's targets."""
    env = BipedWalkEnv(control_hz=control_hz, max_walk_time_s=len(targets) / control_hz)
    env.reset(seed=seed)  # the same episode (disturbances, start pose)
    robot, plan = env.robot, env.plan
    substeps = robot.physics.physics_hz // control_hz
    client, body, joints = robot.client, robot.body, robot.leg_joints
    gains = [robot.physics.position_gain] * len(joints)
    vgains = [robot.physics.velocity_gain] * len(joints)
    efforts = robot._efforts
    last = plan.joints_rad[0]
    dt = 1.0 / control_hz
    targets = [np.array(q).reshape(last.shape) for q in targets]
    start = time.perf_counter()
    for q in targets:
        velocities = ((q - last) / dt).reshape(-1).tolist()
        last = q
        pb.setJointMotorControlArray(body, joints, pb.POSITION_CONTROL,
                                     targetPositions=q.reshape(-1).tolist(),
                                     targetVelocities=velocities, forces=efforts,
                                     positionGains=gains, velocityGains=vgains,
                                     physicsClientId=client)
        for _ in range(substeps):
            pb.stepSimulation(physicsClientId=client)
    wall = time.perf_counter() - start
    env.close()
    return len(targets) / control_hz / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=30.0)
    args = parser.parse_args()
    default_hz = EnvConfig().control_hz
    env_default, targets = env_walk(args.sim_seconds, default_hz)
    floor = replay_floor(targets, default_hz)
    env_every, _ = env_walk(args.sim_seconds, PhysicsConfig().physics_hz)
    walked = len(targets) / default_hz
    print(f"walk of {walked:.1f} s (seed 0, linear law (3, 1), default task)")
    print(f"floor, the same walk's targets replayed: {floor:7.1f} sim-s per wall-s")
    print(f"env at control_hz={default_hz:<3d}:                 {env_default:7.1f} sim-s per "
          f"wall-s   ratio {env_default / floor:.3f}")
    print(f"env at control_hz={PhysicsConfig().physics_hz} (every step):    {env_every:7.1f} "
          f"sim-s per wall-s   ratio {env_every / floor:.3f}")


if __name__ == "__main__":
    main()
