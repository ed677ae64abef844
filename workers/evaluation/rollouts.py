"""Rollouts: pure functions of (genomes, critic parameters, reset seed). No Ray here.

A GA evaluation runs one pair of genomes (agent_x, agent_y) from ``reset(seed)`` for a
window of W seconds. Each agent's frozen critic turns its own plane's reinforcement into r̂
at every control step. Fitness is ``1 / (mean|r̂| + FITNESS_EPSILON)`` over the **whole**
window, with each |r̂| saturated at 1 (the external reinforcement lies in [−1, 1]). After a
fall every remaining step counts |r̂| = 1, and the faller's fitness is capped at
``(share of the window survived) / (1 + ε)``, below the lowest fitness a survivor can have:
a pair that falls early always ranks below a survivor, and a later fall above an earlier
one. The transitions come back for the critics to learn from on the driver.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.agents.critics import critic_from_dict
from biped_marl.agents.frl import FRLLearner
from biped_marl.agents.sam import StochasticActionModifier

from biped_marl.env import AGENTS  # noqa: E402  (the one definition of the two agents)

from .quality import QualityMeter
FITNESS_EPSILON = 1e-3
"""ε of the fitness 1 / (mean|r̂| + ε): bounds the fitness of a perfect prediction (1000)."""
FALL_PENALTY = 1.0
"""|r̂| counted for every window step after a fall."""


@dataclass
class AgentOutcome:
    """One agent's result of one rollout."""

    fitness: float
    mean_abs_r_hat: float
    mean_value: float = 0.0
    """Mean over the window's steps walked of the frozen critic's value v(x[t]): the critic's
    estimate of the discounted reinforcement of the states the genome keeps."""
    mean_tracking_reward: float = 0.0
    """Mean over the window's steps of the plane's Table 4 reinforcement (``r_fuzzy``, in
    [−1, 1]) as measured, −1 for every step after a fall: the no-critic tracking score."""
    transitions: dict = field(default_factory=dict)
    """Arrays ``x`` (n, 2), ``r`` (n,), ``x_next`` (n, 2), ``failed`` (n,)."""


@dataclass
class RolloutResult:
    """Both agents' outcomes plus the walk's own figures."""

    index: int
    walk_time_s: float
    distance_m: float
    planned_distance_m: float
    fell: bool
    success: bool
    steps: int
    agents: dict
    trace: dict | None = None
    """Per-step ZMP trace (time, zmp, desired, model, support bounds per plane) if recorded."""
    compute_s: float = 0.0
    """Wall time the rollout took in its worker (s); for profiling only."""
    quality: dict = field(default_factory=dict)
    """The walk's balance-quality figures (``workers.quality.QualityMeter.figures``)."""


def trace_row(infos: dict) -> dict:
    """One step of a ZMP trace from the env's infos: time, then per plane the measured,
    desired and model ZMP and the support extents (NaN when no sensor is loaded), in m."""
    row = {"time_s": infos["agent_x"]["walk_time_s"]}
    for agent, plane in (("agent_x", "x"), ("agent_y", "y")):
        i = infos[agent]
        support = i["support_m"] or (math.nan, math.nan)
        row.update({f"zmp_{plane}_m": i["zmp_m"], f"desired_{plane}_m": i["zmp_desired_m"],
                    f"model_{plane}_m": i["zmp_model_m"],
                    f"support_{plane}_min_m": support[0],
                    f"support_{plane}_max_m": support[1]})
    return row


def _trace_row(trace: dict, infos: dict) -> None:
    for key, value in trace_row(infos).items():
        trace.setdefault(key, []).append(value)


def missing_steps(steps: int, window_steps: int, fell: bool) -> int:
    """Control steps of the window a fall cut off (each scores as FALL_PENALTY)."""
    return max(window_steps - steps, 0) if fell else 0


def capped_mean_abs(abs_sum: float, missing: int, window_steps: int) -> float:
    """A window's mean|r̂|: the sum of the steps' |r̂| (each saturated at FALL_PENALTY),
    FALL_PENALTY for every step a fall cut off, over the window's steps."""
    return (abs_sum + FALL_PENALTY * missing) / max(window_steps, 1)


def rollout(env, actor_kind: str | dict, genomes: dict, critics: dict, seed: int, max_time_s: float,
            index: int = 0, record: bool = False,
            disturbances: dict | None = None, keep_transitions: bool = True) -> RolloutResult:
    """Run one pair from ``reset(seed)`` for at most ``max_time_s`` (s) with frozen critics.

    ``genomes`` and ``critics`` are keyed by agent; critics are ``to_dict()`` forms;
    ``actor_kind`` is one kind for both agents or a dict of kinds by agent; each actor maps
    its agent's whole observation to the env action (``action(obs)``), while the critics and
    the transitions see the paper's two inputs, the first two of any observation. In
    ``action_mode="joints"`` the quality meter's command is the agent's first joint offset.
    The fitness is taken over the whole walk. ``disturbances`` (a DisturbanceConfig dict), if
    given, replaces the env's disturbance ranges for this walk only. Without
    ``keep_transitions`` the transitions come back empty (walks no critic learns from).
    """
    started = time.perf_counter()
    kinds = actor_kind if isinstance(actor_kind, dict) else dict.fromkeys(AGENTS, actor_kind)
    actors = {a: actor_from_genome(kinds[a], genomes[a]) for a in AGENTS}
    frozen = {a: critic_from_dict(critics[a]) for a in AGENTS}
    window_steps = int(round(max_time_s * env.config.control_hz))
    obs, infos = env.reset(seed=int(seed), options=None if disturbances is None
                           else {"disturbances": disturbances})
    steps_limit = int(round(max_time_s * env.config.control_hz))
    buffers = {a: {"x": [], "r": [], "x_next": [], "failed": []} for a in AGENTS}
    abs_sum = {a: 0.0 for a in AGENTS}
    value_sum = {a: 0.0 for a in AGENTS}
    tracking_sum = {a: 0.0 for a in AGENTS}
    trace: dict | None = {} if record else None
    steps = 0
    fell = False
    meter = QualityMeter(infos)
    while env.agents and steps < steps_limit:
        actions = {a: actors[a].action(obs[a]) for a in AGENTS}
        next_obs, rewards, terms, _, infos = env.step(actions)
        fell = any(terms.values())
        meter.step(infos, (actions["agent_x"][0], actions["agent_y"][0]))
        for a in AGENTS:
            x, x_next = obs[a][:2], next_obs[a][:2]  # the critics see the paper's inputs
            value_x = frozen[a].value(x)  # once: for r̂ and for the value ranking
            r_hat = frozen[a].td_error(x, rewards[a], x_next, start=False, failed=fell,
                                       value_x=value_x)
            if steps < window_steps:
                abs_sum[a] += min(abs(r_hat), FALL_PENALTY)
                value_sum[a] += value_x
                tracking_sum[a] += infos[a]["r_fuzzy"]
            if keep_transitions:
                b = buffers[a]
                b["x"].append(x)
                b["r"].append(rewards[a])
                b["x_next"].append(x_next)
                b["failed"].append(fell)
        if trace is not None:
            _trace_row(trace, infos)
        obs = next_obs
        steps += 1
    missing = missing_steps(steps, window_steps, fell)
    outcomes = {}
    for a in AGENTS:
        mean = capped_mean_abs(abs_sum[a], missing, window_steps)
        fitness = 1.0 / (mean + FITNESS_EPSILON)
        if fell and steps < window_steps:
            fitness = min(fitness, steps / window_steps / (FALL_PENALTY + FITNESS_EPSILON))
        b = buffers[a]
        walked = max(min(steps, window_steps), 1)
        outcomes[a] = AgentOutcome(
            fitness=fitness, mean_abs_r_hat=mean, mean_value=value_sum[a] / walked,
            mean_tracking_reward=(tracking_sum[a] - FALL_PENALTY * missing)
            / max(window_steps, 1),
            transitions={"x": np.array(b["x"], dtype=np.float64).reshape(-1, 2),
                         "r": np.array(b["r"], dtype=np.float64),
                         "x_next": np.array(b["x_next"], dtype=np.float64).reshape(-1, 2),
                         "failed": np.array(b["failed"], dtype=bool)})
    info = infos["agent_x"]
    return RolloutResult(index=index, walk_time_s=info["walk_time_s"],
                         distance_m=info["distance_m"],
                         planned_distance_m=info["planned_distance_m"], fell=fell,
                         success=bool(info["success"]), steps=steps, agents=outcomes,
                         trace=trace, compute_s=time.perf_counter() - started,
                         quality=meter.figures(env.config.control_hz))


def frl_trial(env, actor_kind: str, learners: dict, seed: int, max_time_s: float,
              sam_seeds: dict, record: bool = False) -> tuple[RolloutResult, dict]:
    """One FRL trial from ``reset(seed)``: online critic and actor updates at every step.

    ``learners`` maps each agent to ``{"actor": actor.to_dict(), "critic": critic.to_dict(),
    "learning_rate": η}``; ``sam_seeds`` gives each agent's SAM seed for this trial. Returns
    the trial's result and the learners' new state.
    """
    from biped_marl.agents.agent_types import actor_from_dict

    online = {a: FRLLearner(actor_from_dict(learners[a]["actor"]),
                            critic_from_dict(learners[a]["critic"]),
                            StochasticActionModifier(np.random.default_rng(sam_seeds[a])),
                            learners[a]["learning_rate"]) for a in AGENTS}
    obs, infos = env.reset(seed=int(seed))
    steps_limit = int(round(max_time_s * env.config.control_hz))
    abs_sum = {a: 0.0 for a in AGENTS}
    trace: dict | None = {} if record else None
    steps, fell = 0, False
    while env.agents and steps < steps_limit:
        actions = {a: np.array([online[a].act(obs[a])], np.float32) for a in AGENTS}
        obs, rewards, terms, _, infos = env.step(actions)
        fell = any(terms.values())
        for a in AGENTS:
            abs_sum[a] += abs(online[a].learn(rewards[a], obs[a], failed=fell))
        if trace is not None:
            _trace_row(trace, infos)
        steps += 1
    outcomes = {a: AgentOutcome(fitness=math.nan, mean_abs_r_hat=abs_sum[a] / max(steps, 1))
                for a in AGENTS}
    info = infos["agent_x"]
    result = RolloutResult(index=0, walk_time_s=info["walk_time_s"],
                           distance_m=info["distance_m"],
                           planned_distance_m=info["planned_distance_m"], fell=fell,
                           success=bool(info["success"]), steps=steps, agents=outcomes,
                           trace=trace)
    state = {a: {"actor": online[a].actor.to_dict(), "critic": online[a].critic.to_dict(),
                 "learning_rate": online[a].learning_rate} for a in AGENTS}
    return result, state
