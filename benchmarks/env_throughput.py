"""Env throughput against the raw physics floor, measured in the same run, on one core.

1. Raw floor: ``stepSimulation`` of the same URDF with the same physics settings, the robot
   standing under position control (no reads, no control).
2. The env at the default control_hz, walking the default task with a linear balance law.
3. The env with control at every physics step (control_hz = physics_hz), for information.

Prints simulated seconds per wall second for each and the ratios. Run:
``python benchmarks/env_throughput.py [--sim-seconds 30]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as pb

from biped_marl.disturbances import NO_DISTURBANCES, sample_episode
from biped_marl.env import BipedWalkEnv, EnvConfig
from biped_marl.robot import BipedRobot, PhysicsConfig


def raw_physics_rate(sim_seconds: float) -> float:
    """Simulated s per wall s of bare stepSimulation on the standing robot."""
    env = BipedWalkEnv(max_walk_time_s=5.0)
    plan = env.plan
    env.close()
    robot = BipedRobot(physics=PhysicsConfig())
    robot.load(sample_episode(NO_DISTURBANCES, np.random.default_rng(0), 5.0),
               plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    steps = int(sim_seconds * robot.physics.physics_hz)
    start = time.perf_counter()
    for _ in range(steps):
        pb.stepSimulation(physicsClientId=robot.client)
    wall = time.perf_counter() - start
    robot.close()
    return sim_seconds / wall


def env_rate(sim_seconds: float, control_hz: int) -> float:
    """Simulated s per wall s of env.step with a linear law, resetting after each episode."""
    env = BipedWalkEnv(control_hz=control_hz, max_walk_time_s=sim_seconds)
    obs, _ = env.reset(seed=0)
    simulated = 0.0
    start = time.perf_counter()
    while simulated < sim_seconds:
        if not env.agents:
            obs, _ = env.reset(seed=1)
        actions = {a: np.array([-3.0 * obs[a][0] - 1.0 * obs[a][1]], np.float32)
                   for a in env.agents}
        obs, *_ = env.step(actions)
        simulated += 1.0 / control_hz
    wall = time.perf_counter() - start
    env.close()
    return simulated / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=30.0)
    args = parser.parse_args()
    raw = raw_physics_rate(args.sim_seconds)
    default_hz = EnvConfig().control_hz
    env_default = env_rate(args.sim_seconds, default_hz)
    env_every = env_rate(args.sim_seconds, PhysicsConfig().physics_hz)
    print(f"raw physics floor:               {raw:7.1f} sim-s per wall-s")
    print(f"env at control_hz={default_hz:<3d}:          {env_default:7.1f} sim-s per wall-s"
          f"   ratio {env_default / raw:.3f}")
    print(f"env at control_hz={PhysicsConfig().physics_hz} (every step): {env_every:7.1f} "
          f"sim-s per wall-s   ratio {env_every / raw:.3f}")


if __name__ == "__main__":
    main()
