"""Shared fixtures: short, undisturbed walks."""

import numpy as np
import pytest

from biped_marl.disturbances import NO_DISTURBANCES, sample_episode
from biped_marl.gait import GaitConfig, plan_gait
from biped_marl.robot import BipedRobot, PhysicsConfig


@pytest.fixture(scope="session")
def plan():
    """A 15 s nominal plan at the physics rate."""
    return plan_gait(GaitConfig(), 15.0, PhysicsConfig().dt_s)


@pytest.fixture
def standing_robot(plan):
    """A robot standing in the gait's initial pose on the clean floor, settled for 1 s."""
    robot = BipedRobot()
    episode = sample_episode(NO_DISTURBANCES, np.random.default_rng(0), 10.0)
    robot.load(episode, plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    robot.step(240)
    yield robot
    robot.close()
