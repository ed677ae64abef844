"""Analytic inverse and forward kinematics of the 5-DOF legs (numpy, SIMD-independent bits).

The trunk is kept upright and each sole flat, so a leg's five angles follow in closed form
from the vector ``d`` from its hip joint to its ankle joint (m, trunk frame = world frame):

- ``hip_roll`` turns the leg plane about x: ``phi = atan2(d_y, -d_z)``;
- ``knee`` and ``hip_pitch`` solve the two-link chain in that plane (knee bent forward,
  ``knee >= 0``);
- ``ankle_pitch = -(hip_pitch + knee)`` and ``ankle_roll = -hip_roll`` keep the sole flat.

Sign conventions (right-hand rule): positive ``hip_pitch`` swings the foot backward, positive
``knee`` bends the shank backward, positive ``hip_roll`` moves the foot to the left (+y).
All functions broadcast over leading array dimensions. Transcendentals go through libm and
products are summed in a fixed order (``fixed_order``), so the bits are the same on any CPU.
"""

from __future__ import annotations

import math

import numpy as np

from .fixed_order import libm
from .geometry import DEFAULT_GEOMETRY, BipedGeometry


def leg_ik(hip_to_ankle_m: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Joint angles (rad), shape (..., 5) in LEG_JOINTS order, for hip→ankle vectors (..., 3).

    Raises ValueError if a target is out of reach (longer than the straight leg).
    """
    d = np.asarray(hip_to_ankle_m, dtype=float)
    if d.shape[-1] != 3:
        raise ValueError(f"hip_to_ankle_m must end in a 3-vector, got shape {d.shape}")
    l1, l2 = geo.thigh_length_m, geo.shank_length_m
    roll = libm(math.atan2, d[..., 1], -d[..., 2])
    down = np.sqrt(d[..., 1] ** 2 + d[..., 2] ** 2)  # length in the rolled leg plane
    pitch, knee = planar_leg_ik(d[..., 0], down, l1, l2)
    return np.stack([roll, pitch, knee, -(pitch + knee), -roll], axis=-1)


def _cos_knee(forward: np.ndarray, down: np.ndarray, thigh_m: float, shank_m: float):
    reach_sq = forward ** 2 + down ** 2
    cos_knee = (reach_sq - thigh_m ** 2 - shank_m ** 2) / (2.0 * thigh_m * shank_m)
    if np.any(cos_knee > 1.0 + 1e-9) or np.any(cos_knee < -1.0 - 1e-9):
        raise ValueError("leg IK target out of reach: hip-to-ankle distance exceeds the leg")
    return np.clip(cos_knee, -1.0, 1.0)


def planar_leg_ik(forward_m, down_m, thigh_m: float, shank_m: float):
    """(hip_pitch, knee) in rad for an ankle ``forward_m`` ahead of and ``down_m`` below the hip."""
    forward = np.asarray(forward_m, dtype=float)
    down = np.asarray(down_m, dtype=float)
    cos_knee = _cos_knee(forward, down, thigh_m, shank_m)
    knee = libm(math.acos, cos_knee)
    sin_knee = np.sqrt(1.0 - cos_knee * cos_knee)
    line = libm(math.atan2, -forward, down)  # angle of the hip→ankle line from straight down
    inner = libm(math.atan2, shank_m * sin_knee, thigh_m + shank_m * cos_knee)
    return line - inner, knee


def _rot_x(a):
    c, s = libm(math.cos, a), libm(math.sin, a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1),
                     np.stack([zero, s, c], -1)], -2)


def _rot_y(a):
    c, s = libm(math.cos, a), libm(math.sin, a)
    one, zero = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1),
                     np.stack([-s, zero, c], -1)], -2)


def _mat3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stacked 3 × 3 products (..., 3, 3), summed in a fixed order (no BLAS)."""
    return (a[..., :, 0, None] * b[..., None, 0, :] + a[..., :, 1, None] * b[..., None, 1, :]
            + a[..., :, 2, None] * b[..., None, 2, :])


def _vec3(a: np.ndarray, v) -> np.ndarray:
    """Stacked matrix-vector products (..., 3), summed in a fixed order."""
    v = np.asarray(v, dtype=float)
    return a[..., :, 0] * v[..., 0, None] + a[..., :, 1] * v[..., 1, None] \
        + a[..., :, 2] * v[..., 2, None]


def leg_fk(angles_rad: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY):
    """Forward kinematics of one leg from its hip joint, in the trunk frame.

    Returns ``(knee_m, ankle_m, foot_rotation)``: the knee and ankle positions (..., 3) and the
    sole's rotation matrix (..., 3, 3).
    """
    q = np.asarray(angles_rad, dtype=float)
    r_hip = _mat3(_rot_x(q[..., 0]), _rot_y(q[..., 1]))
    r_knee = _mat3(r_hip, _rot_y(q[..., 2]))
    r_ankle = _mat3(r_knee, _rot_y(q[..., 3]))
    r_foot = _mat3(r_ankle, _rot_x(q[..., 4]))
    down = np.array([0.0, 0.0, -1.0])
    knee = geo.thigh_length_m * _vec3(r_hip, down)
    ankle = knee + geo.shank_length_m * _vec3(r_knee, down)
    return knee, ankle, r_foot


def _foot_local_z(geo: BipedGeometry) -> tuple[float, float]:
    foot_mass = geo.foot_mass_kg + 4 * geo.pad_mass_kg
    plate_z = -geo.plate_centre_below_ankle_m
    pad_z = -geo.pad_centre_below_ankle_m
    return foot_mass, (geo.foot_mass_kg * plate_z + 4 * geo.pad_mass_kg * pad_z) / foot_mass


def _leg_com(knee, ankle, foot_com, geo: BipedGeometry) -> np.ndarray:
    foot_mass, _ = _foot_local_z(geo)
    total = (geo.thigh_mass_kg * (0.5 * knee) + geo.shank_mass_kg * (0.5 * (knee + ankle))
             + geo.ankle_link_mass_kg * ankle + foot_mass * foot_com)
    return total / geo.leg_mass_kg


def link_com_offsets(angles_rad: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY):
    """Mass-weighted CoM of one leg relative to its hip joint (m), shape (..., 3)."""
    q = np.asarray(angles_rad, dtype=float)
    knee, ankle, r_foot = leg_fk(q, geo)
    _, foot_z = _foot_local_z(geo)
    foot_com = ankle + _vec3(r_foot, np.array([0.0, 0.0, foot_z]))
    return _leg_com(knee, ankle, foot_com, geo)


def flat_sole_com_offsets(hip_to_ankle_m: np.ndarray,
                          geo: BipedGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """``link_com_offsets(leg_ik(d))`` (m, (..., 3)) from algebra and sqrt alone.

    With the trunk upright and the sole flat, the knee lies in the rolled leg plane where the
    thigh and shank circles meet (bent forward), and the foot is unrotated. No
    transcendental is needed, so the gait planner's fixed point is vectorised and exact.
    """
    d = np.asarray(hip_to_ankle_m, dtype=float)
    l1, l2 = geo.thigh_length_m, geo.shank_length_m
    down = np.sqrt(d[..., 1] ** 2 + d[..., 2] ** 2)
    forward = d[..., 0]
    _cos_knee(forward, down, l1, l2)  # the reach check
    reach = np.sqrt(forward ** 2 + down ** 2)
    along = (l1 * l1 - l2 * l2 + reach * reach) / (2.0 * reach)
    across = np.sqrt(np.maximum(l1 * l1 - along * along, 0.0))
    knee_forward = (along * forward + across * down) / reach
    knee_down = (along * down - across * forward) / reach
    scale = knee_down / down
    knee = np.stack([knee_forward, scale * d[..., 1], scale * d[..., 2]], axis=-1)
    _, foot_z = _foot_local_z(geo)
    foot_com = d + np.array([0.0, 0.0, foot_z])
    return _leg_com(knee, d, foot_com, geo)
