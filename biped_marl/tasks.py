"""Named disturbance presets. ``DEFAULT_DISTURBANCES`` is the calibrated default task."""

from __future__ import annotations

from .disturbances import DisturbanceConfig, NO_DISTURBANCES

DEFAULT_DISTURBANCES = DisturbanceConfig(
    push_impulse_ns=(4.0, 8.0),
)
"""The default task; its calibration is in the README (benchmarks/calibration.py)."""

PRESETS = {"default": DEFAULT_DISTURBANCES, "none": NO_DISTURBANCES}
"""Disturbance presets by name, for CLIs."""
