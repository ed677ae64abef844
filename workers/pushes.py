"""Single pushes: their directions, the task ranges of one push, and the capture-point bound.

One home for what the push-recovery benchmark (``benchmarks/push_recovery.py``) and the robust
protocol's push validation (``workers.push_validation``) both walk: one push of a given size,
direction and time, on a scenario that keeps the task's other disturbances.
"""

from __future__ import annotations

import math
from functools import lru_cache

from biped_marl.geometry import DEFAULT_GEOMETRY, GRAVITY_M_S2
from biped_marl.tasks import PRESETS

DIRECTIONS_DEG = {"forward": 0.0, "backward": 180.0, "left": 90.0, "right": -90.0}
"""Push directions (degrees, 0 = +x, 90 = +y, as ``DisturbanceConfig.push_direction_deg``)."""
PLANE_OF = {"forward": "x", "backward": "x", "left": "y", "right": "y"}
"""The plane each push direction loads: x sagittal, y frontal."""
NO_LATER_PUSH_S = 1e6
"""The push interval (s) that keeps a walk to its one push."""


def capture_point_bound(com_height_m: float) -> dict:
    """J_max = m·ω·d per plane (N·s), standing, ankle strategy alone (Hof et al. 2005): m the
    robot's mass (kg), ω = √(g/z) at the CoM height z (m), d the half foot (length in x,
    width in y; m)."""
    if not (math.isfinite(com_height_m) and com_height_m > 0):
        raise ValueError(f"com_height_m must be a height > 0 (m), got {com_height_m!r}")
    geo = DEFAULT_GEOMETRY
    omega = math.sqrt(GRAVITY_M_S2 / com_height_m)
    half = {"x": geo.foot_size_m[0] / 2, "y": geo.foot_size_m[1] / 2}
    return {plane: geo.total_mass_kg * omega * d for plane, d in half.items()}


@lru_cache(maxsize=1)
def gait_facts() -> tuple[float, float]:
    """(gait cycle in s, CoM height of the nominal walk in m) of the default env, from its
    gait plan (numpy only: no simulator is started)."""
    from dataclasses import replace

    from biped_marl.env import EnvConfig
    from biped_marl.gait import plan_gait

    cfg = EnvConfig()
    planner = replace(cfg.gait, com_height_scale=cfg.gait.com_height_scale
                      * cfg.disturbances.planner_com_height_scale)  # as the env plans
    plan = plan_gait(planner, 1.0, cfg.physics.dt_s, DEFAULT_GEOMETRY)
    return 2 * cfg.gait.step_period_s, float(plan.com_height_m)


def single_push_ranges(disturbances: str, impulse_ns: float, direction_deg: float,
                       at_s: float) -> dict:
    """The ``disturbances`` preset's ranges with one push of ``impulse_ns`` (N·s) in
    ``direction_deg`` (degrees) at ``at_s`` (s), and no other push."""
    if disturbances not in PRESETS:
        raise ValueError(f"disturbances must be one of {sorted(PRESETS)}, got "
                         f"{disturbances!r}")
    ranges = PRESETS[disturbances].to_dict()
    ranges.update(push_first_s=(at_s, at_s), push_impulse_ns=(impulse_ns, impulse_ns),
                  push_direction_deg=(direction_deg, direction_deg),
                  push_interval_s=(NO_LATER_PUSH_S, NO_LATER_PUSH_S))
    return ranges
