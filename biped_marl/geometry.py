"""The biped's body plan: link sizes, masses and joint limits, in SI units.

This is the single source of the robot's geometry. ``urdf/build_urdf.py`` writes
``urdf/biped.urdf`` from it, and the kinematics (``kinematics.py``) and sensors read it, so the
model, the IK and the sensor layout can never disagree. A test checks that the shipped URDF
is exactly what the builder produces.

Frames: x forward (sagittal), y left (frontal), z up. Pitch joints turn about +y, roll joints
about +x. With all joints at zero the legs hang straight and the soles are flat.
"""

from __future__ import annotations

from dataclasses import dataclass, field

LEG_JOINTS: tuple[str, ...] = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
"""The 5 revolute joints of each leg, from the trunk to the foot."""

SIDES: tuple[str, ...] = ("left", "right")
SENSOR_NAMES: tuple[str, ...] = ("toe_left", "toe_right", "heel_left", "heel_right")
JOINTS_PER_LEG = len(LEG_JOINTS)
"""5: the joint stride of every (leg, joint) array."""
SENSORS_PER_FOOT = len(SENSOR_NAMES)
"""4 load cells per sole; sensor arrays run left foot first, in SENSOR_NAMES order."""
N_SENSORS = len(SIDES) * SENSORS_PER_FOOT
"""8 load cells in all."""
GRAVITY_M_S2 = 9.81
"""Standard gravity (m/s²)."""
"""The 4 force sensors of each foot, named by their place on the sole."""


@dataclass(frozen=True)
class ServoLimits:
    """Limits of one joint's servo.

    The defaults describe a large smart servo of the research-humanoid class (a 40 N·m peak,
    7 rad/s no-load actuator); the ranges are those of a human-like leg.
    """

    lower_rad: float
    """Lower joint limit (rad)."""
    upper_rad: float
    """Upper joint limit (rad)."""
    effort_nm: float = 40.0
    """Peak torque (N·m)."""
    velocity_rad_s: float = 7.0
    """No-load speed (rad/s)."""


def _default_limits() -> dict[str, ServoLimits]:
    deg = 3.141592653589793 / 180.0
    return {
        "hip_roll": ServoLimits(-30 * deg, 30 * deg),
        "hip_pitch": ServoLimits(-100 * deg, 60 * deg),
        "knee": ServoLimits(0.0, 130 * deg),
        "ankle_pitch": ServoLimits(-60 * deg, 60 * deg),
        "ankle_roll": ServoLimits(-30 * deg, 30 * deg),
    }


@dataclass(frozen=True)
class BipedGeometry:
    """Sizes (m) and masses (kg) of the 12 kg, 0.70 m hip-height biped."""

    trunk_size_m: tuple[float, float, float] = (0.20, 0.24, 0.20)
    """Trunk box (x, y, z)."""
    trunk_mass_kg: float = 6.0
    """Trunk mass."""
    hip_half_width_m: float = 0.06
    """Lateral distance from the trunk centre to each hip joint."""
    hip_below_trunk_centre_m: float = 0.10
    """Height of the trunk centre above the hip joints."""
    hip_link_mass_kg: float = 0.3
    """The small link between hip roll and hip pitch."""
    thigh_length_m: float = 0.31
    """Hip pitch axis to knee axis."""
    thigh_mass_kg: float = 1.0
    """Thigh mass."""
    shank_length_m: float = 0.31
    """Knee axis to ankle axis."""
    shank_mass_kg: float = 0.8
    """Shank mass."""
    limb_width_m: float = 0.055
    """Square cross-section of thigh and shank boxes."""
    ankle_link_mass_kg: float = 0.2
    """The small link between ankle pitch and ankle roll."""
    ankle_height_m: float = 0.08
    """Ankle axis above the bottom of the sensor pads."""
    foot_size_m: tuple[float, float, float] = (0.18, 0.10, 0.02)
    """Sole plate (x, y, z)."""
    foot_mass_kg: float = 0.6
    """Sole plate mass."""
    pad_radius_m: float = 0.005
    """Each force-sensor pad is a hemisphere-tipped load cell, modelled as a sphere of this
    radius under the sole; the pads are the only parts of the foot that collide."""
    pad_inset_m: float = 0.01
    """Pad centres sit this far inside the sole's edges."""
    pad_mass_kg: float = 0.025
    """Each pad's mass."""
    limits: dict[str, ServoLimits] = field(default_factory=_default_limits, hash=False)
    """Servo limits per joint name of LEG_JOINTS."""

    @property
    def leg_mass_kg(self) -> float:
        """Mass of one leg, hip link to pads (kg)."""
        return (self.hip_link_mass_kg + self.thigh_mass_kg + self.shank_mass_kg
                + self.ankle_link_mass_kg + self.foot_mass_kg + 4 * self.pad_mass_kg)

    @property
    def total_mass_kg(self) -> float:
        """Whole robot (kg)."""
        return self.trunk_mass_kg + 2 * self.leg_mass_kg

    @property
    def pad_centre_below_ankle_m(self) -> float:
        """Depth of the pad centres below the ankle axis (m)."""
        return self.ankle_height_m - self.pad_radius_m

    @property
    def plate_centre_below_ankle_m(self) -> float:
        """Depth of the sole plate's centre below the ankle axis (m)."""
        return self.ankle_height_m - 2 * self.pad_radius_m - self.foot_size_m[2] / 2

    @property
    def hip_height_m(self) -> float:
        """Hip joint height above the ground with straight legs (m)."""
        return self.thigh_length_m + self.shank_length_m + self.ankle_height_m

    @property
    def pad_offsets_m(self) -> tuple[tuple[float, float], ...]:
        """(x, y) of each sensor pad centre from the ankle axis, ordered as SENSOR_NAMES."""
        half_x = self.foot_size_m[0] / 2 - self.pad_inset_m
        half_y = self.foot_size_m[1] / 2 - self.pad_inset_m
        return ((half_x, half_y), (half_x, -half_y), (-half_x, half_y), (-half_x, -half_y))

    def hip_offset_m(self, side: str) -> tuple[float, float, float]:
        """Hip joint position in the trunk frame (m)."""
        sign = 1.0 if side == "left" else -1.0
        return (0.0, sign * self.hip_half_width_m, -self.hip_below_trunk_centre_m)


DEFAULT_GEOMETRY = BipedGeometry()
