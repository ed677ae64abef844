"""The disturbances a real biped meets, as seeded options.

Each option is a range; every episode draws its own values from the episode's reset seed, so
``reset(seed=s)`` always meets the same disturbances. A range ``(a, a)`` is a fixed value and
``(0, 0)`` switches a disturbance off. :data:`NO_DISTURBANCES` is the clean lab floor.

The env's default, :data:`DEFAULT_DISTURBANCES`, is the calibrated task (docs/calibration.md):
random pushes every few seconds plus a little of everything else.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from .geometry import GRAVITY_M_S2

Range = tuple[float, float]

MAX_SLOPE_DEG = 15.0
"""Largest ground slope accepted (degrees): beyond it the pads slide and the fall test, which
is written for level ground, no longer means a fall."""
MAX_PAYLOAD_KG = 12.0
"""Largest payload accepted (kg): the robot's own mass, well within what the payload's fixed
constraint (1e4 N) holds."""
MAX_PAYLOAD_OFFSET_M = 0.3
"""Largest payload offset from the trunk centre along any axis (m)."""


@dataclass(frozen=True)
class DisturbanceConfig:
    """Ranges from which each episode's disturbances are drawn uniformly."""

    push_first_s: Range = (2.0, 4.0)
    """Time of the first push (s)."""
    push_interval_s: Range = (3.0, 6.0)
    """Time from one push to the next (s)."""
    push_impulse_ns: Range = (0.0, 0.0)
    """Size of each push: impulse on the trunk (N·s)."""
    push_duration_s: float = 0.1
    """Each push is a constant force over this time (s)."""
    push_direction_deg: Range = (-180.0, 180.0)
    """Horizontal push direction, 0 = forward (+x), 90 = left (+y) (degrees)."""
    payload_mass_kg: Range = (0.0, 0.0)
    """Mass fixed on the trunk (kg), at most MAX_PAYLOAD_KG (12 kg)."""
    payload_offset_x_m: Range = (0.0, 0.0)
    """Payload position ahead of the trunk centre (m)."""
    payload_offset_y_m: Range = (0.0, 0.0)
    """Payload position left of the trunk centre (m)."""
    payload_offset_z_m: float = 0.12
    """Payload height above the trunk centre (m)."""
    trunk_mass_scale: Range = (1.0, 1.0)
    """Model mismatch: the real trunk's mass over the planner's model; must be > 0 (at 0
    pybullet would make the trunk static)."""
    planner_com_height_scale: float = 1.0
    """Model mismatch: the planner's LIPM CoM height over the true one (fixed per env)."""
    slope_pitch_deg: Range = (0.0, 0.0)
    """Ground slope along x, uphill positive (degrees), within ±MAX_SLOPE_DEG (15°)."""
    slope_roll_deg: Range = (0.0, 0.0)
    """Ground slope along y, rising to the left positive (degrees), within ±15°."""
    force_noise_n: float = 0.0
    """Standard deviation of Gaussian noise on each force reading (N)."""
    foot_friction: Range = (0.8, 0.8)
    """Coulomb friction coefficient between the sole pads and the ground."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                if len(value) != 2 or not all(math.isfinite(v) for v in value):
                    raise ValueError(f"DisturbanceConfig.{f.name} must be a finite (low, high) "
                                     f"pair, got {value!r}")
                if value[0] > value[1]:
                    raise ValueError(f"DisturbanceConfig.{f.name}: low > high in {value!r}")
            elif not math.isfinite(value):
                raise ValueError(f"DisturbanceConfig.{f.name} must be finite, got {value!r}")
        nonneg = ("push_impulse_ns", "payload_mass_kg", "trunk_mass_scale", "foot_friction")
        for name in nonneg:
            if getattr(self, name)[0] < 0:
                raise ValueError(f"DisturbanceConfig.{name} must be >= 0, got "
                                 f"{getattr(self, name)!r}")
        if self.push_interval_s[0] <= 0 or self.push_duration_s <= 0:
            raise ValueError("DisturbanceConfig: push_interval_s and push_duration_s must be > 0")
        if self.trunk_mass_scale[0] <= 0:
            raise ValueError(f"DisturbanceConfig.trunk_mass_scale must be > 0, got "
                             f"{self.trunk_mass_scale!r}")
        for name in ("slope_pitch_deg", "slope_roll_deg"):
            if max(abs(v) for v in getattr(self, name)) > MAX_SLOPE_DEG:
                raise ValueError(f"DisturbanceConfig.{name} must lie within ±{MAX_SLOPE_DEG:g}°,"
                                 f" got {getattr(self, name)!r}")
        if self.payload_mass_kg[1] > MAX_PAYLOAD_KG:
            raise ValueError(f"DisturbanceConfig.payload_mass_kg must be at most "
                             f"{MAX_PAYLOAD_KG:g} kg, got {self.payload_mass_kg!r}")
        offsets = (*self.payload_offset_x_m, *self.payload_offset_y_m, self.payload_offset_z_m)
        if max(abs(v) for v in offsets) > MAX_PAYLOAD_OFFSET_M:
            raise ValueError(f"DisturbanceConfig: payload offsets must lie within "
                             f"±{MAX_PAYLOAD_OFFSET_M:g} m of the trunk centre")
        if self.force_noise_n < 0 or self.planner_com_height_scale <= 0:
            raise ValueError("DisturbanceConfig: force_noise_n must be >= 0 and "
                             "planner_com_height_scale > 0")

    def to_dict(self) -> dict:
        """Plain-dict form, for configs and logs."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "DisturbanceConfig":
        """Inverse of :meth:`to_dict`; unknown keys raise ValueError."""
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown disturbance option(s) {sorted(unknown)}; "
                             f"expected some of {sorted(known)}")
        return cls(**{k: tuple(float(x) for x in v) if isinstance(v, (list, tuple, np.ndarray))
                      else v for k, v in data.items()})


@dataclass(frozen=True)
class Push:
    """One push on the trunk: start time (s), world force (N) along x and y, duration (s)."""

    start_s: float
    force_x_n: float
    force_y_n: float
    duration_s: float


@dataclass(frozen=True)
class EpisodeDisturbances:
    """The values drawn for one episode."""

    pushes: tuple[Push, ...]
    payload_mass_kg: float
    payload_offset_m: tuple[float, float, float]
    trunk_mass_scale: float
    slope_pitch_deg: float
    slope_roll_deg: float
    force_noise_n: float
    foot_friction: float

    def gravity_m_s2(self, g: float = GRAVITY_M_S2) -> tuple[float, float, float]:
        """Gravity in the ground's frame: a slope tilts it (uphill pitch pulls toward −x)."""
        p, r = math.radians(self.slope_pitch_deg), math.radians(self.slope_roll_deg)
        return (-g * math.sin(p), -g * math.cos(p) * math.sin(r),
                -g * math.cos(p) * math.cos(r))


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    low, high = bounds
    return float(low) if low == high else float(rng.uniform(low, high))


def sample_episode(cfg: DisturbanceConfig, rng: np.random.Generator,
                   horizon_s: float) -> EpisodeDisturbances:
    """Draw one episode's disturbances over ``horizon_s`` seconds from ``rng``."""
    pushes = []
    t = _uniform(rng, cfg.push_first_s)
    while cfg.push_impulse_ns[1] > 0 and t < horizon_s:
        impulse = _uniform(rng, cfg.push_impulse_ns)
        angle = math.radians(_uniform(rng, cfg.push_direction_deg))
        force = impulse / cfg.push_duration_s
        pushes.append(Push(t, force * math.cos(angle), force * math.sin(angle),
                           cfg.push_duration_s))
        t += _uniform(rng, cfg.push_interval_s)
    return EpisodeDisturbances(
        pushes=tuple(pushes),
        payload_mass_kg=_uniform(rng, cfg.payload_mass_kg),
        payload_offset_m=(_uniform(rng, cfg.payload_offset_x_m),
                          _uniform(rng, cfg.payload_offset_y_m), cfg.payload_offset_z_m),
        trunk_mass_scale=_uniform(rng, cfg.trunk_mass_scale),
        slope_pitch_deg=_uniform(rng, cfg.slope_pitch_deg),
        slope_roll_deg=_uniform(rng, cfg.slope_roll_deg),
        force_noise_n=cfg.force_noise_n,
        foot_friction=_uniform(rng, cfg.foot_friction),
    )


NO_DISTURBANCES = DisturbanceConfig()
"""The clean lab floor: no pushes, no payload, flat ground, exact model, no noise."""
