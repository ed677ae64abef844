"""Named disturbance presets. ``DEFAULT_DISTURBANCES`` is the calibrated default task.

Why this default (README, "Task calibration", from ``benchmarks/calibration.py``): with
compliant servos the nominal gait is not self-stabilising, so it falls within seconds
without balance feedback even on a clean floor. The default adds everyday disturbances of a
real robot on top (payload, trunk-mass mismatch, slope, force noise, friction), at sizes a
good linear balance law rejects, so that seeds differ. Pushes are off by default: with
compliant servos even 0.3–0.8 N·s pushes every 8–15 s toppled every linear law tried within
120 s in most seeds. ``PUSHED`` keeps them, as a harder preset.
"""

from __future__ import annotations

from .disturbances import NO_DISTURBANCES, DisturbanceConfig

DEFAULT_DISTURBANCES = DisturbanceConfig(
    payload_mass_kg=(0.0, 0.5),
    payload_offset_x_m=(-0.02, 0.02),
    payload_offset_y_m=(-0.02, 0.02),
    trunk_mass_scale=(0.95, 1.05),
    slope_pitch_deg=(-0.5, 0.5),
    slope_roll_deg=(-0.5, 0.5),
    force_noise_n=1.0,
    foot_friction=(0.7, 1.0),
)
"""The default task; its calibration is in the README (benchmarks/calibration.py)."""

PUSHED = DisturbanceConfig(**{**DEFAULT_DISTURBANCES.to_dict(), "push_first_s": (4.0, 8.0),
                              "push_interval_s": (8.0, 15.0),
                              "push_impulse_ns": (0.3, 0.8)})
"""The default task plus small random pushes on the trunk."""

PRESETS = {"default": DEFAULT_DISTURBANCES, "pushed": PUSHED, "none": NO_DISTURBANCES}
"""Disturbance presets by name, for CLIs."""
