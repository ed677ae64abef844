"""Named disturbance presets. ``DEFAULT_DISTURBANCES`` is the calibrated default task.

Why this default (docs/calibration.md, from ``benchmarks/calibration.py``): with
compliant servos the nominal gait is not self-stabilising, so it falls within seconds
without balance feedback. On top come the everyday disturbances of a real robot: small
random pushes on the trunk every few seconds, an unknown payload, a trunk-mass mismatch, a
slight slope, force-sensor noise and varying friction. Their sizes were chosen so that a
well-tuned linear balance law rejects them while Table 3's initial law (θ ≈ −6.6·(obs0 +
obs1)) mostly does not: the GA has work to do.
"""

from __future__ import annotations

from .disturbances import NO_DISTURBANCES, DisturbanceConfig

DEFAULT_DISTURBANCES = DisturbanceConfig(
    push_first_s=(3.0, 6.0),
    push_interval_s=(4.0, 8.0),
    push_impulse_ns=(0.5, 1.5),
    payload_mass_kg=(0.0, 1.0),
    payload_offset_x_m=(-0.03, 0.03),
    payload_offset_y_m=(-0.05, 0.05),
    trunk_mass_scale=(0.95, 1.05),
    slope_pitch_deg=(-0.5, 0.5),
    slope_roll_deg=(-1.0, 1.0),
    force_noise_n=1.0,
    foot_friction=(0.7, 1.0),
)
"""The default task; its calibration is in docs/calibration.md (benchmarks/calibration.py)."""

HARD = DisturbanceConfig(**{**DEFAULT_DISTURBANCES.to_dict(), "push_impulse_ns": (1.0, 3.0)})
"""The default task with pushes of 1–3 N·s: a 3 N·s sideways push in single support moves
the capture point past the foot's edge, so even good linear laws fall in most seeds."""

PRESETS = {"default": DEFAULT_DISTURBANCES, "hard": HARD, "none": NO_DISTURBANCES}
"""Disturbance presets by name, for CLIs."""
