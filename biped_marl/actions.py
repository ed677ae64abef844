"""The env's action checks: a dict of both agents' actions, and one agent's action against its
box, with an error that names the agent and what was expected (nothing is applied when one
raises)."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

_FLOAT_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


def validated_actions(actions, agents: tuple, validate: Callable[[str, object], list]) -> dict:
    """The actions of ``agents`` checked by ``validate(agent, raw)``; ValueError for a
    non-dict, an unknown agent key or a missing one."""
    if not isinstance(actions, dict):
        raise ValueError(f"actions must be a dict keyed by agent, got "
                         f"{type(actions).__name__}")
    if len(actions) != len(agents) or any(a not in actions for a in agents):
        unknown = set(actions) - set(agents)
        if unknown:
            raise ValueError(f"actions has unknown agent key(s) "
                             f"{sorted(map(str, unknown))}; expected {list(agents)}")
        missing = [a for a in agents if a not in actions]
        raise ValueError(f"actions is missing agent {missing[0]!r}; expected keys "
                         f"{list(agents)}")
    return {agent: validate(agent, actions[agent]) for agent in agents}


def checked_action(agent: str, raw, shape: tuple, low: float, high: float,
                   action_mode: str) -> list[float]:
    """One agent's action as plain floats, clipped to [low, high] (degrees); ValueError
    naming the agent for ``None``, a non-numeric, complex or boolean action, a shape other
    than ``shape`` (no flattening), and NaN or inf."""
    if type(raw) is np.ndarray and raw.dtype in _FLOAT_DTYPES and raw.shape == shape:
        values = raw.tolist()  # the per-step fast path: same floats as the checks below
        if all(math.isfinite(v) for v in values):
            return [low if v < low else (high if v > high else v) for v in values]
    expected = f"a real array of shape {shape} ({action_mode} mode)"
    if raw is None:
        raise ValueError(f"action of {agent} is None; expected {expected}")
    try:
        value = np.asarray(raw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action of {agent} must be {expected}, got {raw!r}") from exc
    if value.dtype.kind not in "iuf":
        raise ValueError(f"action of {agent} must be {expected}, got dtype {value.dtype} "
                         f"({raw!r})")
    if value.shape != shape:
        raise ValueError(f"action of {agent} must have shape {shape} "
                         f"({action_mode} mode), got shape {value.shape}")
    out = []
    for v in value.astype(np.float64).tolist():
        if not math.isfinite(v):
            raise ValueError(f"action of {agent} must be finite, got {value.tolist()}")
        out.append(low if v < low else (high if v > high else v))  # documented clip
    return out
