"""Evaluative feedback: Eq. 12 and Table 4, alone and on the robot."""

import numpy as np
import pytest

from biped_marl import biped_walk_v1
from biped_marl.disturbances import DisturbanceConfig
from biped_marl.env import AGENTS
from biped_marl.feedback import crisp_feedback, fuzzy_feedback


def test_fuzzy_feedback_is_higher_for_small_errors():
    assert fuzzy_feedback(0.0, 0.0) == pytest.approx(1.0)  # Very Good
    assert fuzzy_feedback(1.0, 1.0) == pytest.approx(-1.0)  # Very Bad
    assert fuzzy_feedback(0.1, 0.1) > fuzzy_feedback(0.6, 0.1) > fuzzy_feedback(0.9, 0.1)
    assert fuzzy_feedback(-0.3, 0.2) == fuzzy_feedback(0.3, -0.2)  # uses |Δ|
    assert fuzzy_feedback(0.5, 0.0) == pytest.approx(0.5)  # Small, Zero: Good
    assert fuzzy_feedback(0.0, 1.0) == pytest.approx(0.0)  # Zero, Big: OK


def test_crisp_feedback_follows_eq12():
    assert crisp_feedback(0.0, -0.09, 0.09, 0.0, 0.4) == 0.0
    assert crisp_feedback(0.085, -0.09, 0.09, 0.0, 0.4) == -1.0  # inside S, not the margin
    assert crisp_feedback(0.0, -0.09, 0.09, 0.5, 0.4) == -1.0  # too fast
    assert crisp_feedback(0.0, np.nan, np.nan, 0.0, 0.4) == -1.0  # no support


def test_crisp_signal_fires_on_a_pushed_robot_before_it_falls():
    push = DisturbanceConfig(push_first_s=(2.0, 2.0), push_interval_s=(100.0, 100.0),
                             push_impulse_ns=(12.0, 12.0), push_direction_deg=(0.0, 0.0))
    env = biped_walk_v1.parallel_env(disturbances=push, max_walk_time_s=8.0)
    obs, _ = env.reset(seed=0)
    first_alarm, fall_time = None, None
    while env.agents:
        actions = {a: np.array([-3.0 * obs[a][0] - 1.0 * obs[a][1]], np.float32)
                   for a in env.agents}
        obs, rewards, terms, _, infos = env.step(actions)
        t = infos["agent_x"]["walk_time_s"]
        if t > 2.0 and first_alarm is None and infos["agent_x"]["r_crisp"] < 0:
            first_alarm = t
        if any(terms.values()):
            fall_time = t
    env.close()
    assert fall_time is not None, "a 12 N·s forward push should topple the robot"
    assert first_alarm is not None and first_alarm < fall_time - 0.1


def test_fuzzy_reward_is_the_agents_reward_in_fuzzy_mode():
    env = biped_walk_v1.parallel_env(feedback="fuzzy", max_walk_time_s=1.0)
    env.reset(seed=0)
    _, rewards, _, _, infos = env.step({a: np.zeros(1, np.float32) for a in AGENTS})
    for a in AGENTS:
        assert rewards[a] == infos[a]["r_fuzzy"]
