"""Single pushes: their directions, the task ranges of one push, and the capture-point bound.

One home for what the push-recovery benchmark (``benchmarks/push_recovery.py``) and the robust
protocol's push validation (``workers.training.push_validation``) both walk: one push of a given size,
direction and time, on a scenario that keeps the task's other disturbances.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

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


def hip_strategy_gain(com_height_m: float, trunk_angle_rad: float,
                      torque_nm: float, speed_rad_s: float, plane: str = "x") -> float:
    """The impulse (N·s) that swinging the trunk at the hips adds to the ankle's bound, by
    the flywheel model of the capture point (Pratt et al. 2006).

    A hip torque τ shifts the effective centre of pressure by τ/(m·g) while it acts. The
    trunk (inertia J about the hip axis) turns at most ``trunk_angle_rad`` and at most
    ``speed_rad_s``; the torque ``torque_nm`` (both hips) speeds it up, may coast, then
    stops it: τ(s) = +τ for T_a, 0 for T_c, −τ for T_a. A standing robot then captures
    capture points Δ = (1/(m·g)) ∫ ω·e^{−ωs}·τ(s) ds farther out, an impulse of m·ω·Δ.
    ``plane`` "x" pitches the trunk (sagittal pushes), "y" rolls it (frontal pushes).
    """
    geo = DEFAULT_GEOMETRY
    if min(trunk_angle_rad, torque_nm, speed_rad_s) < 0 or com_height_m <= 0:
        raise ValueError("hip_strategy_gain: the CoM height must be > 0 (m) and the angle "
                         "(rad), torque (N·m) and speed (rad/s) >= 0")
    if plane not in ("x", "y"):
        raise ValueError(f"hip_strategy_gain: plane must be 'x' or 'y', got {plane!r}")
    length, width, height = geo.trunk_size_m
    side = length if plane == "x" else width  # the trunk's extent across the turning axis
    inertia = geo.trunk_mass_kg * ((side ** 2 + height ** 2) / 12
                                   + geo.hip_below_trunk_centre_m ** 2)
    if trunk_angle_rad == 0 or torque_nm == 0 or speed_rad_s == 0:
        return 0.0
    accel = torque_nm / inertia
    t_a = min(math.sqrt(trunk_angle_rad / accel), speed_rad_s / accel)
    t_c = (trunk_angle_rad - accel * t_a * t_a) / (accel * t_a)  # coasting at the top speed
    omega = math.sqrt(GRAVITY_M_S2 / com_height_m)
    e = lambda t: math.exp(-omega * t)  # noqa: E731
    shift = (1 - e(t_a)) - (e(t_a + t_c) - e(2 * t_a + t_c))
    m = geo.total_mass_kg
    return m * omega * torque_nm / (m * GRAVITY_M_S2) * shift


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


def j50(impulses: np.ndarray, survival: np.ndarray) -> float:
    """The impulse where survival first drops below 0.5, interpolated linearly; the first
    impulse must be 0 (the unpushed baseline): 0.0 if it is already below, inf if survival
    never drops below 0.5 on the grid."""
    xs, ys = np.asarray(impulses, dtype=float), np.asarray(survival, dtype=float)
    if xs[0] != 0.0:
        raise ValueError(f"j50 needs the unpushed baseline first (impulse 0), got {xs[0]}")
    if ys[0] < 0.5:
        return 0.0
    for k in range(1, len(xs)):
        if ys[k] < 0.5:
            return float(xs[k - 1] + (ys[k - 1] - 0.5) / (ys[k - 1] - ys[k])
                         * (xs[k] - xs[k - 1]))
    return math.inf


def scenario_survival(frame, direction: str, grid=None) -> tuple:
    """A push grid's walks in one direction (a DataFrame of ``push_recovery.csv``'s rows) as
    (impulses, scenarios, survived): the impulses (N·s, ascending, 0 first), the (seed
    index, phase) scenarios in order, and the scenarios × impulses matrix of survival
    (the mean over a cell's walks: 0 or 1 each). ``grid`` fixes the impulse columns."""
    part = frame[frame["direction"] == direction]
    if part.empty:
        raise ValueError(f"the push grid has no walks in direction {direction!r}")
    table = part.pivot_table(index=["seed_index", "phase"], columns="impulse_ns",
                             values="survived", aggfunc="mean").sort_index()
    if grid is not None:
        table = table.reindex(columns=np.asarray(grid, dtype=float))
    return (table.columns.to_numpy(dtype=float), list(table.index),
            table.to_numpy(dtype=float))
