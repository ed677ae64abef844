"""Learner cost per control step, against one env step, measured in the same run.

1. GA evaluation step: both agents' policy plus their frozen critics' r̂ (``td_error``).
2. FRL step: both agents' policy, SAM, critic TD update and actor gradient update.
Each is printed as a share of one ``env.step`` at the default control rate (goal ≤ 15 %).
Run: ``python benchmarks/learner_cost.py``.
"""

from __future__ import annotations

import time

import numpy as np

from biped_marl.agents.agent_types import get_agent_type, initial_actor, initial_critic
from biped_marl.agents.frl import FRLLearner
from biped_marl.agents.sam import StochasticActionModifier
from biped_marl.env import BipedWalkEnv


def env_step_seconds(steps: int = 1200) -> float:
    """Mean wall time of one env.step with a linear law (s)."""
    env = BipedWalkEnv()
    obs, _ = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            obs, _ = env.reset(seed=1)
        obs, *_ = env.step({a: np.array([-3 * o[0] - o[1]], np.float32) for a, o in obs.items()})
    seconds = (time.perf_counter() - start) / steps
    env.close()
    return seconds


def ga_step_seconds(agent_name: str, steps: int = 20000) -> float:
    """Mean wall time of policy + frozen-critic r̂ for both agents (s)."""
    t = get_agent_type(agent_name)
    rng = np.random.default_rng(0)
    agents = [(initial_actor(t, rng), initial_critic(t, rng)) for _ in range(2)]
    xs = np.random.default_rng(1).uniform(-1, 1, (steps + 1, 2))
    start = time.perf_counter()
    for k in range(steps):
        x, x_next = xs[k], xs[k + 1]
        for actor, critic in agents:
            actor.act(x[0], x[1])
            critic.td_error(x, 0.0, x_next)
    return (time.perf_counter() - start) / steps


def frl_step_seconds(agent_name: str, steps: int = 10000) -> float:
    """Mean wall time of one FRL step (act with SAM, then learn) for both agents (s)."""
    t = get_agent_type(agent_name)
    rng = np.random.default_rng(0)
    learners = [FRLLearner(initial_actor(t, rng), initial_critic(t, rng),
                           StochasticActionModifier(np.random.default_rng(i))) for i in range(2)]
    xs = np.random.default_rng(1).uniform(-1, 1, (steps + 1, 2))
    start = time.perf_counter()
    for k in range(steps):
        for learner in learners:
            learner.act(xs[k])
            learner.learn(-1.0 if k % 7 == 0 else 0.0, xs[k + 1], failed=False)
    return (time.perf_counter() - start) / steps


def main() -> None:
    env_s = env_step_seconds()
    print(f"env step (control_hz=60):        {env_s * 1e6:8.1f} µs")
    for name in ("garl", "gafrl-a", "gafrl-b"):
        s = ga_step_seconds(name)
        print(f"GA eval step, {name:<8s}:         {s * 1e6:8.1f} µs  = {s / env_s:6.1%} of an env step")
    for name in ("frl-nn", "frl-a", "frl-b"):
        s = frl_step_seconds(name)
        print(f"FRL step, {name:<8s}:             {s * 1e6:8.1f} µs  = {s / env_s:6.1%} of an env step")


if __name__ == "__main__":
    main()
