"""What defines a biped_walk_v1 env: ``EnvConfig``, validated on construction."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .disturbances import DisturbanceConfig
from .feedback import FEEDBACKS
from .gait import GaitConfig
from .robot import PhysicsConfig
from .tasks import DEFAULT_DISTURBANCES

OBS_MODES = ("paper", "full")
ACTION_MODES = ("swing", "joints")
MAX_WALK_TIME_LIMIT_S = 600.0
"""Longest walk an env accepts (s): the gait is planned for the whole horizon up front
(about 6 MB per minute of walk)."""


def default_disturbances() -> DisturbanceConfig:
    """The calibrated default task (docs/calibration.md)."""
    return DEFAULT_DISTURBANCES


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a biped_walk_v1 env."""

    obs_mode: str = "paper"
    """"paper": [Δzmp/pos_scale, Δżmp/rate_scale]; "full" adds joints, trunk, contacts."""
    action_mode: str = "swing"
    """"swing": body-swing angle θ (degrees); "joints": per-joint offsets (degrees)."""
    feedback: str = "crisp"
    """"crisp" (Eq. 12) or "fuzzy" (Table 4): each agent's reward."""
    disturbances: DisturbanceConfig = field(default_factory=default_disturbances)
    """Disturbance ranges; the default is the calibrated task."""
    control_hz: int = 60
    """Control (agent decision) rate; must divide physics_hz and be >= 50."""
    max_walk_time_s: float = 120.0
    """Truncation time (s); the paper's success criterion is 120 s."""
    gait: GaitConfig = field(default_factory=GaitConfig)
    """The nominal walk."""
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    """Simulation constants."""
    render_mode: str | None = None
    """None, "rgb_array" (offscreen H×W×3 uint8) or "human" (pybullet GUI)."""
    swing_time_constant_s: float = 0.3
    """Bandwidth of the body-swing actuation: commands pass a first-order lag (s)."""

    def __post_init__(self) -> None:
        for name, allowed in (("obs_mode", OBS_MODES), ("action_mode", ACTION_MODES),
                              ("feedback", FEEDBACKS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"EnvConfig.{name} must be one of {allowed}, got "
                                 f"{getattr(self, name)!r}")
        if self.render_mode not in (None, "rgb_array", "human"):
            raise ValueError("EnvConfig.render_mode must be None, 'rgb_array' or 'human', got "
                             f"{self.render_mode!r}")
        if not isinstance(self.control_hz, int) or self.control_hz < 50 or \
                self.physics.physics_hz % self.control_hz:
            raise ValueError(f"EnvConfig.control_hz must be an integer >= 50 dividing "
                             f"physics_hz={self.physics.physics_hz}, got {self.control_hz!r}")
        if not (isinstance(self.max_walk_time_s, (int, float))
                and 0 < self.max_walk_time_s <= MAX_WALK_TIME_LIMIT_S):
            raise ValueError(f"EnvConfig.max_walk_time_s must lie in (0, "
                             f"{MAX_WALK_TIME_LIMIT_S:g}] s, got {self.max_walk_time_s!r}")
        if not (math.isfinite(self.swing_time_constant_s) and self.swing_time_constant_s >= 0):
            raise ValueError("EnvConfig.swing_time_constant_s must be a finite number >= 0, got "
                             f"{self.swing_time_constant_s!r}")
        if not isinstance(self.disturbances, DisturbanceConfig):
            raise ValueError("EnvConfig.disturbances must be a DisturbanceConfig, got "
                             f"{type(self.disturbances).__name__}")

    def to_dict(self) -> dict:
        """Plain nested dict, for config files."""
        return asdict(self)
