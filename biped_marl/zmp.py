"""ZMP from the foot sensors and from the CoM motion, and the support area. Pure numpy.

- **Measured ZMP**: the centre of pressure (CoP) of the 8 sole sensors, in world (x, y).
- **Model ZMP**: from the multibody's CoM motion, ``p = c_xy - c_z (c̈_xy - g_xy) / (c̈_z - g_z)``
  (the cart-table formula with the vertical acceleration kept), low-pass filtered so that one
  heel strike does not make a one-sample spike.
- **Capture point** (instantaneous, Hof 2005; Pratt 2006): ``ξ = c_xy + ċ_xy / ω`` with
  ``ω = √(g / c_z)``, where the CoM would come to rest over a point foot; a balance that keeps
  ξ inside the support needs no step.
- **Support area S**: the convex hull of the loaded sensor points. ``S_x`` and ``S_y`` are its
  extents; the hull's extents equal the extents of the loaded points.

The CoP of the sensors always lies inside their hull, so Eq. 12's "ZMP in S" test is made on
the **model ZMP** against S **shrunk by** ``SUPPORT_MARGIN_M`` on each side: it warns before the
robot actually tips, when the CoM motion asks for more than the feet can give.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import GRAVITY_M_S2, SENSORS_PER_FOOT

LOADED_THRESHOLD_N = 10.0
"""A sensor counts as loaded (part of S) above this normal force (N)."""
SUPPORT_MARGIN_M = 0.01
"""S is shrunk by this much on each side for the support test of Eq. 12 (m)."""
MODEL_ZMP_TIME_CONSTANT_S = 0.05
"""Time constant of the first-order low-pass on the model ZMP (s)."""


def cop_xy(forces: list, points: list) -> tuple[float, float] | None:
    """CoP (x, y) in m of normal forces (N) at sensor points ((x, y) in m), as plain lists
    (the env's step calls this every control step); None when nothing is loaded. The sums
    run in sensor order, so the bits never depend on a vectorised reduction."""
    total = 0.0
    for f in forces:
        total += f
    if total <= 1e-9:
        return None
    x = y = 0.0
    for f, (px, py) in zip(forces, points):
        x += f * px
        y += f * py
    return x / total, y / total


def support_box(forces: list, points: list, threshold_n: float = LOADED_THRESHOLD_N
                ) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) in m of the loaded sensor points (plain lists); NaN when
    no sensor carries more than ``threshold_n``."""
    loaded = [p for f, p in zip(forces, points) if f > threshold_n]
    if not loaded:
        return (math.nan,) * 4
    xs = [p[0] for p in loaded]
    ys = [p[1] for p in loaded]
    return min(xs), max(xs), min(ys), max(ys)


def support_feet(forces: list, threshold_n: float = LOADED_THRESHOLD_N) -> tuple[bool, bool]:
    """Whether each foot (left, right) has a sensor in the support area: a sensor carrying
    more than ``threshold_n`` (N), as ``support_box`` counts them (plain list of 8 forces)."""
    return (any(f > threshold_n for f in forces[:SENSORS_PER_FOOT]),
            any(f > threshold_n for f in forces[SENSORS_PER_FOOT:2 * SENSORS_PER_FOOT]))


def foot_extents(points: list) -> tuple:
    """Per axis (x, then y), each foot's (left, then right) extent (min, max) in m over its 4
    sensor positions (plain list of 8 (x, y) points)."""
    out = []
    for axis in (0, 1):
        feet = []
        for foot in (0, 1):
            values = [points[foot * SENSORS_PER_FOOT + k][axis] for k in range(SENSORS_PER_FOOT)]
            feet.append((min(values), max(values)))
        out.append(tuple(feet))
    return tuple(out)


def centre_of_pressure(forces_n: np.ndarray, points_xy_m: np.ndarray) -> np.ndarray:
    """CoP (x, y) in m of normal forces (N,) at points (N, 2); NaN when nothing is loaded."""
    cop = cop_xy(np.asarray(forces_n, dtype=float).reshape(-1).tolist(),
                 np.asarray(points_xy_m, dtype=float).reshape(-1, 2).tolist())
    return np.full(2, np.nan) if cop is None else np.array(cop)


def support_extents(forces_n: np.ndarray, points_xy_m: np.ndarray,
                    threshold_n: float = LOADED_THRESHOLD_N) -> np.ndarray:
    """(x_min, x_max, y_min, y_max) of S in m; NaN when no sensor is loaded."""
    return np.array(support_box(np.asarray(forces_n, dtype=float).reshape(-1).tolist(),
                                np.asarray(points_xy_m, dtype=float).reshape(-1, 2).tolist(),
                                threshold_n))


def support_polygon(forces_n: np.ndarray, points_xy_m: np.ndarray,
                    threshold_n: float = LOADED_THRESHOLD_N) -> np.ndarray:
    """Convex hull (K, 2) of the loaded sensor points, counter-clockwise (monotone chain)."""
    loaded = np.asarray(forces_n) > threshold_n
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points_xy_m)[loaded]})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def inside_support(value_m: float, low_m: float, high_m: float,
                   margin_m: float = SUPPORT_MARGIN_M) -> bool:
    """Whether a ZMP coordinate lies within [low + margin, high − margin] (False if S is empty)."""
    if math.isnan(low_m) or math.isnan(value_m):
        return False
    return (low_m + margin_m) <= value_m <= (high_m - margin_m)


class ModelZmp:
    """Filtered model ZMP from CoM position and velocity samples taken every ``dt_s`` seconds."""

    def __init__(self, dt_s: float, gravity_m_s2: tuple[float, float, float],
                 time_constant_s: float = MODEL_ZMP_TIME_CONSTANT_S) -> None:
        self.dt_s = dt_s
        self.gravity = gravity_m_s2
        self.alpha = dt_s / (time_constant_s + dt_s)
        self._last_velocity: tuple[float, float, float] | None = None
        self.value: tuple[float, float] = (math.nan, math.nan)

    def update(self, com_m, com_velocity_m_s) -> tuple[float, float]:
        """Add one sample; return the filtered model ZMP (x, y) in m."""
        gx, gy, gz = self.gravity
        if self._last_velocity is None:
            ax = ay = az = 0.0
        else:
            lx, ly, lz = self._last_velocity
            ax = (com_velocity_m_s[0] - lx) / self.dt_s
            ay = (com_velocity_m_s[1] - ly) / self.dt_s
            az = (com_velocity_m_s[2] - lz) / self.dt_s
        self._last_velocity = (com_velocity_m_s[0], com_velocity_m_s[1], com_velocity_m_s[2])
        denom = max(az - gz, 0.1)  # a CoM in free fall has no ZMP; keep it finite
        raw_x = com_m[0] - com_m[2] * (ax - gx) / denom
        raw_y = com_m[1] - com_m[2] * (ay - gy) / denom
        if math.isnan(self.value[0]):
            self.value = (raw_x, raw_y)
        else:
            a = self.alpha
            self.value = (self.value[0] + a * (raw_x - self.value[0]),
                          self.value[1] + a * (raw_y - self.value[1]))
        return self.value


def capture_point(com_m, com_velocity_m_s) -> tuple[float, float]:
    """Instantaneous capture point (x, y) in m of a CoM at ``com_m`` (m) moving at
    ``com_velocity_m_s`` (m/s): ``c + ċ / ω``, ``ω = √(g / c_z)`` (1/s); NaN for a CoM at or
    below the ground."""
    if not com_m[2] > 0.0:
        return math.nan, math.nan
    omega = math.sqrt(GRAVITY_M_S2 / com_m[2])
    return (com_m[0] + com_velocity_m_s[0] / omega, com_m[1] + com_velocity_m_s[1] / omega)


def foot_centre(points: list, foot: int) -> tuple[float, float]:
    """Mean (x, y) of one foot's 4 sensor positions (foot 0 left, 1 right), in a fixed order."""
    a = foot * SENSORS_PER_FOOT
    p0, p1, p2, p3 = points[a], points[a + 1], points[a + 2], points[a + 3]
    return ((p0[0] + p1[0] + p2[0] + p3[0]) / SENSORS_PER_FOOT,
            (p0[1] + p1[1] + p2[1] + p3[1]) / SENSORS_PER_FOOT)


def feet_loaded(forces_n: np.ndarray) -> np.ndarray:
    """Whether each foot (left, right) carries more than the loaded threshold (N), summed in
    a fixed order."""
    f = forces_n.tolist()
    return np.array([f[0] + f[1] + f[2] + f[3] > LOADED_THRESHOLD_N,
                     f[4] + f[5] + f[6] + f[7] > LOADED_THRESHOLD_N])
