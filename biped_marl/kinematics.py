"""Analytic inverse and forward kinematics of the 5-DOF legs, in pure numpy.

The trunk is kept upright and each sole flat, so a leg's five angles follow in closed form
from the vector ``d`` from its hip joint to its ankle joint (m, trunk frame = world frame):

- ``hip_roll`` turns the leg plane about x: ``phi = atan2(d_y, -d_z)``;
- ``knee`` and ``hip_pitch`` solve the two-link chain in that plane (knee bent forward,
  ``knee >= 0``);
- ``ankle_pitch = -(hip_pitch + knee)`` and ``ankle_roll = -hip_roll`` keep the sole flat.

Sign conventions (right-hand rule): positive ``hip_pitch`` swings the foot backward, positive
``knee`` bends the shank backward, positive ``hip_roll`` moves the foot to the left (+y).
All functions broadcast over leading array dimensions.
"""

from __future__ import annotations

import numpy as np

from .geometry import DEFAULT_GEOMETRY, BipedGeometry


def leg_ik(hip_to_ankle_m: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Joint angles (rad), shape (..., 5) in LEG_JOINTS order, for hip→ankle vectors (..., 3).

    Raises ValueError if a target is out of reach (longer than the straight leg).
    """
    d = np.asarray(hip_to_ankle_m, dtype=float)
    if d.shape[-1] != 3:
        raise ValueError(f"hip_to_ankle_m must end in a 3-vector, got shape {d.shape}")
    l1, l2 = geo.thigh_length_m, geo.shank_length_m
    roll = np.arctan2(d[..., 1], -d[..., 2])
    down = np.sqrt(d[..., 1] ** 2 + d[..., 2] ** 2)  # length in the rolled leg plane
    pitch, knee = planar_leg_ik(d[..., 0], down, l1, l2)
    return np.stack([roll, pitch, knee, -(pitch + knee), -roll], axis=-1)


def planar_leg_ik(forward_m, down_m, thigh_m: float, shank_m: float):
    """(hip_pitch, knee) in rad for an ankle ``forward_m`` ahead of and ``down_m`` below the hip."""
    forward = np.asarray(forward_m, dtype=float)
    down = np.asarray(down_m, dtype=float)
    reach_sq = forward ** 2 + down ** 2
    cos_knee = (reach_sq - thigh_m ** 2 - shank_m ** 2) / (2.0 * thigh_m * shank_m)
    if np.any(cos_knee > 1.0 + 1e-9) or np.any(cos_knee < -1.0 - 1e-9):
        raise ValueError("leg IK target out of reach: hip-to-ankle distance exceeds the leg")
    knee = np.arccos(np.clip(cos_knee, -1.0, 1.0))
    line = np.arctan2(-forward, down)  # angle of the hip→ankle line from straight down
    inner = np.arctan2(shank_m * np.sin(knee), thigh_m + shank_m * np.cos(knee))
    return line - inner, knee


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c, -s], -1),
                     np.stack([zero, s, c], -1)], -2)


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1),
                     np.stack([-s, zero, c], -1)], -2)


def leg_fk(angles_rad: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY):
    """Forward kinematics of one leg from its hip joint, in the trunk frame.

    Returns ``(knee_m, ankle_m, foot_rotation)``: the knee and ankle positions (..., 3) and the
    sole's rotation matrix (..., 3, 3).
    """
    q = np.asarray(angles_rad, dtype=float)
    r_hip = _rot_x(q[..., 0]) @ _rot_y(q[..., 1])
    r_knee = r_hip @ _rot_y(q[..., 2])
    r_ankle = r_knee @ _rot_y(q[..., 3])
    r_foot = r_ankle @ _rot_x(q[..., 4])
    down = np.array([0.0, 0.0, -1.0])
    knee = geo.thigh_length_m * (r_hip @ down)
    ankle = knee + geo.shank_length_m * (r_knee @ down)
    return knee, ankle, r_foot


def link_com_offsets(angles_rad: np.ndarray, geo: BipedGeometry = DEFAULT_GEOMETRY):
    """Mass-weighted CoM of one leg relative to its hip joint (m), shape (..., 3)."""
    q = np.asarray(angles_rad, dtype=float)
    knee, ankle, r_foot = leg_fk(q, geo)
    r_hip = _rot_x(q[..., 0]) @ _rot_y(q[..., 1])
    down = np.array([0.0, 0.0, -1.0])
    thigh_com = 0.5 * geo.thigh_length_m * (r_hip @ down)
    shank_com = 0.5 * (knee + ankle)
    plate_z = -geo.plate_centre_below_ankle_m
    pad_z = -geo.pad_centre_below_ankle_m
    foot_mass = geo.foot_mass_kg + 4 * geo.pad_mass_kg
    foot_local_z = (geo.foot_mass_kg * plate_z + 4 * geo.pad_mass_kg * pad_z) / foot_mass
    foot_com = ankle + r_foot @ np.array([0.0, 0.0, foot_local_z])
    total = (geo.thigh_mass_kg * thigh_com + geo.shank_mass_kg * shank_com
             + geo.ankle_link_mass_kg * ankle + foot_mass * foot_com)
    return total / geo.leg_mass_kg
