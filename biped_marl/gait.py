"""The gait synthesizer: footsteps, desired ZMP, LIPM preview control and leg IK.

The nominal walk is planned once per configuration, at the physics rate:

1. **Footsteps** ``k = 0, 1, 2, ...`` at ``x_k = k * step_length_m``, alternating right (k even)
   and left, at ``y = ∓foot_spacing_m / 2``. Both feet start at ``x = 0``.
2. **Desired ZMP** (paper §5.3): in single support it runs from the heel (``x_k - heel_toe_m``)
   through the foot centre to the toe (``x_k + heel_toe_m``) of the stance foot; in double
   support it ramps **continuously** to the heel of the next stance foot, so that Δżmp has no
   jump at a step.
3. **CoM** from Kajita's LIPM preview control (cart-table model, integral action, preview of
   ``preview_s``), solved with a discrete Riccati equation.
4. **Trunk** positions such that the whole-body CoM (all links, from ``kinematics``) lands on
   the planned CoM; the trunk stays upright at a constant height.
5. **Swing foot**: minimum-jerk horizontal motion and a ``(1 - cos)`` lift of ``foot_lift_m``.
6. **Joint angles** from the analytic IK, with both soles flat.

Body-swing corrections (the agents' actions) go on top, see :func:`swing_joint_targets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .geometry import DEFAULT_GEOMETRY, GRAVITY_M_S2, BipedGeometry
from . import fixed_order as fo
from .kinematics import flat_sole_com_offsets, leg_ik



@dataclass(frozen=True)
class GaitConfig:
    """The nominal walk. Times in s, lengths in m."""

    step_length_m: float = 0.08
    """Forward advance of the footprints per step (a stride is two steps)."""
    step_period_s: float = 0.6
    """One step: single support plus double support."""
    double_support_fraction: float = 0.25
    """Share of each step spent in double support."""
    foot_lift_m: float = 0.03
    """Peak height of the swing foot above the ground."""
    foot_spacing_m: float = 0.12
    """Lateral distance between the two feet's centres."""
    heel_toe_m: float = 0.03
    """Desired ZMP runs from this far behind the foot centre (heel) to this far ahead (toe)."""
    hip_height_m: float = 0.66
    """Hip joint height while walking (knees slightly bent; 0.70 is straight)."""
    start_hold_s: float = 0.4
    """Standing still at the start, ZMP between the feet."""
    start_shift_s: float = 0.6
    """Ramp of the ZMP onto the first stance foot before the first step."""
    preview_s: float = 1.6
    """Preview horizon of the LIPM controller."""
    preview_qe: float = 1.0
    """Weight on the ZMP tracking error in the preview controller's cost."""
    preview_r: float = 1e-6
    """Weight on the CoM jerk in the preview controller's cost."""
    com_height_scale: float = 1.0
    """Planner's CoM height over the true one: ≠ 1 is a model mismatch."""

    def __post_init__(self) -> None:
        positive = ("step_period_s", "foot_spacing_m", "hip_height_m", "preview_s",
                    "preview_qe", "preview_r", "com_height_scale")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"GaitConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.double_support_fraction < 1.0:
            raise ValueError("GaitConfig.double_support_fraction must be in (0, 1), got "
                             f"{self.double_support_fraction}")

    @property
    def single_support_s(self) -> float:
        """Duration of single support in one step (s)."""
        return self.step_period_s * (1.0 - self.double_support_fraction)

    @property
    def double_support_s(self) -> float:
        """Duration of double support in one step (s)."""
        return self.step_period_s * self.double_support_fraction

    @property
    def first_step_s(self) -> float:
        """Time at which the first foot lifts (s)."""
        return self.start_hold_s + self.start_shift_s


@dataclass(frozen=True)
class GaitPlan:
    """A planned walk, sampled every ``dt_s``. Arrays are read-only."""

    dt_s: float
    time_s: np.ndarray
    """(T,) sample times."""
    zmp_desired_m: np.ndarray
    """(T, 2) desired ZMP (x, y)."""
    com_m: np.ndarray
    """(T, 3) planned whole-body CoM."""
    trunk_m: np.ndarray
    """(T, 3) planned trunk centre."""
    ankle_m: np.ndarray
    """(T, 2, 3) planned ankle joint positions (left, right)."""
    joints_rad: np.ndarray
    """(T, 2, 5) nominal joint angles (left, right) in LEG_JOINTS order."""
    leg_plane_m: np.ndarray
    """(T, 2, 2) each leg's (forward, down) hip→ankle vector in its rolled plane."""
    zmp_weight_left: np.ndarray
    """(T,) share of the desired ZMP anchored on the left foot (the rest on the right)."""
    com_height_m: float
    """The CoM height the LIPM assumed."""
    swing_lever_m: float
    """Nominal hip height above the ankles: the lever of a body-swing angle."""

    def planned_distance_m(self, index: int) -> float:
        """How far the planned CoM has advanced at sample ``index`` (m)."""
        return float(self.com_m[index, 0] - self.com_m[0, 0])


def _ramp(a: float, b: float, s: np.ndarray) -> np.ndarray:
    return a + (b - a) * s


def plan_footsteps_and_zmp(cfg: GaitConfig, duration_s: float, dt_s: float,
                           geo: BipedGeometry = DEFAULT_GEOMETRY):
    """Sample times, desired ZMP (T, 2), ankles (T, 2, 3), support phase (T,), left weight (T,).

    The left weight says how much the desired ZMP hangs on the left foot (the right foot has
    the rest): it lets the env re-anchor the desired ZMP on where the feet really are.
    """
    n = int(round(duration_s / dt_s)) + 1
    t = np.arange(n) * dt_s
    half = cfg.foot_spacing_m / 2
    zmp = np.zeros((n, 2))
    ankle = np.zeros((n, 2, 3))
    ankle[:, 0, 1], ankle[:, 1, 1] = half, -half
    ankle[:, :, 2] = geo.ankle_height_m
    support = np.zeros(n, dtype=np.int8)
    weight_left = np.full(n, 0.5)

    def foot_x(k: int) -> float:
        return max(k, 0) * cfg.step_length_m

    def foot_side(k: int) -> int:  # 0 left, 1 right; footstep 0 is the right foot
        return 1 if k % 2 == 0 else 0

    def foot_y(k: int) -> float:
        return -half if foot_side(k) == 1 else half

    # start: hold between the feet, then shift onto the heel of footstep 0
    hold = t < cfg.start_hold_s
    shift = (t >= cfg.start_hold_s) & (t < cfg.first_step_s)
    s = (t[shift] - cfg.start_hold_s) / cfg.start_shift_s
    zmp[hold] = 0.0
    zmp[shift, 0] = _ramp(0.0, foot_x(0) - cfg.heel_toe_m, s)
    zmp[shift, 1] = _ramp(0.0, foot_y(0), s)
    weight_left[shift] = 0.5 * (1.0 - s)

    t_ss, t_ds = cfg.single_support_s, cfg.double_support_s
    walking = t >= cfg.first_step_s
    tw = t[walking] - cfg.first_step_s
    k_step = np.floor(tw / cfg.step_period_s).astype(int) + 1  # step k: stance on k-1
    phase = tw - (k_step - 1) * cfg.step_period_s
    idx = np.nonzero(walking)[0]
    for k in np.unique(k_step):
        sel = k_step == k
        rows, ph = idx[sel], phase[sel]
        sx, sy = foot_x(k - 1), foot_y(k - 1)
        nx, ny = foot_x(k), foot_y(k)
        ss = ph < t_ss
        u = ph[ss] / t_ss
        zmp[rows[ss], 0] = _ramp(sx - cfg.heel_toe_m, sx + cfg.heel_toe_m, u)
        zmp[rows[ss], 1] = sy
        ds = ~ss
        v = (ph[ds] - t_ss) / t_ds
        zmp[rows[ds], 0] = _ramp(sx + cfg.heel_toe_m, nx - cfg.heel_toe_m, v)
        zmp[rows[ds], 1] = _ramp(sy, ny, v)
        stance, swing = foot_side(k - 1), foot_side(k)
        support[rows[ss]] = 1 + stance
        weight_left[rows[ss]] = 1.0 if stance == 0 else 0.0
        weight_left[rows[ds]] = (1.0 - v) if stance == 0 else v
        # ankle trajectories: stance foot holds, swing foot travels during single support
        ankle[rows, stance, 0] = sx
        prev_x = foot_x(k - 2)
        u3 = u * u * u
        m = u3 * (10.0 + u * (-15.0 + 6.0 * u))  # minimum jerk 10u³ − 15u⁴ + 6u⁵
        ankle[rows[ss], swing, 0] = prev_x + (nx - prev_x) * m
        lift = 1.0 - fo.libm(math.cos, (2.0 * math.pi) * u)
        ankle[rows[ss], swing, 2] += cfg.foot_lift_m * 0.5 * lift
        ankle[rows[ds], swing, 0] = nx
    return t, zmp, ankle, support, weight_left


@lru_cache(maxsize=16)
def preview_gains(dt_s: float, com_height_m: float, horizon: int, qe: float, r: float):
    """Kajita's LIPM preview gains ``(A, B, C, Gi, Gx, Gp)`` for one axis.

    Small-matrix algebra in Python floats (``fixed_order``): no BLAS or LAPACK, so the gains
    have the same bits on every CPU.
    """
    a = [[1.0, dt_s, dt_s * dt_s / 2], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]]
    b = [[dt_s * dt_s * dt_s / 6], [dt_s * dt_s / 2], [dt_s]]
    c = [[1.0, 0.0, -com_height_m / GRAVITY_M_S2]]
    ca, cb = fo.matmul(c, a)[0], fo.matmul(c, b)[0][0]
    aa = [[1.0, *ca], [0.0, *a[0]], [0.0, *a[1]], [0.0, *a[2]]]
    bb = [[cb], *b]
    q = [[qe if i == j == 0 else 0.0 for j in range(4)] for i in range(4)]
    p = _solve_dare(aa, bb, q, r)
    bt = fo.transpose(bb)
    denom = r + fo.matmul(fo.matmul(bt, p), bb)[0][0]
    k = [v / denom for v in fo.matmul(fo.matmul(bt, p), aa)[0]]
    gi, gx = k[0], k[1:]
    ac = [[aa[i][j] - bb[i][0] * k[j] for j in range(4)] for i in range(4)]
    act = fo.transpose(ac)
    x = [[-row[0]] for row in fo.matmul(act, p)]  # −Acᵀ P [1 0 0 0]ᵀ
    gp = [0.0] * horizon
    gp[0] = -gi
    for j in range(1, horizon):
        gp[j] = fo.matmul(bt, x)[0][0] / denom
        x = fo.matmul(act, x)
    return (np.array(a), np.array(b)[:, 0], np.array(c[0]), gi, np.array(gx), np.array(gp))


def _solve_dare(a, b, q, r, tol=1e-12, max_iter=200):
    """Discrete algebraic Riccati equation by the structure-preserving doubling algorithm."""
    g = [[v / r for v in row] for row in fo.matmul(b, fo.transpose(b))]
    ak, gk, hk = a, g, q
    eye = fo.identity(len(a))
    for _ in range(max_iter):
        w = fo.inverse(fo.add(eye, fo.matmul(gk, hk)))
        akt = fo.transpose(ak)
        a_next = fo.matmul(fo.matmul(ak, w), ak)
        g_next = fo.add(gk, fo.matmul(fo.matmul(fo.matmul(ak, w), gk), akt))
        h_next = fo.add(hk, fo.matmul(fo.matmul(fo.matmul(akt, hk), w), ak))
        change = max(abs(x - y) for rn, rh in zip(h_next, hk) for x, y in zip(rn, rh))
        size = max(abs(x) for row in h_next for x in row)
        ak, gk, hk = a_next, g_next, h_next
        if change <= tol * max(1.0, size):
            return hk
    raise RuntimeError("LIPM preview: Riccati iteration did not converge")


def lipm_preview_com(zmp_ref: np.ndarray, dt_s: float, com_height_m: float,
                     cfg: GaitConfig) -> np.ndarray:
    """CoM (T, 2) whose cart-table ZMP tracks ``zmp_ref`` (T, 2), from rest at ``zmp_ref[0]``."""
    horizon = int(round(cfg.preview_s / dt_s))
    a, b, c, gi, gx, gp = preview_gains(dt_s, com_height_m, horizon, cfg.preview_qe,
                                        cfg.preview_r)
    n = zmp_ref.shape[0]
    padded = np.vstack([zmp_ref, np.repeat(zmp_ref[-1:], horizon + 1, axis=0)])
    com = np.zeros((n, 2))
    for axis in range(2):
        ref = padded[:, axis]
        # preview term for every k: sum_j gp[j] * ref[k + 1 + j]
        preview = fo.correlate(ref[1:], gp.tolist(), n).tolist()
        ref_list = ref.tolist()
        c0, c2, gx0, gx1, gx2 = float(c[0]), float(c[2]), *map(float, gx)
        b0, b1, b2 = map(float, b)
        x0, x1, x2 = ref_list[0], 0.0, 0.0
        err_sum = 0.0
        for k in range(n):
            com[k, axis] = x0
            err_sum += (c0 * x0 + c2 * x2) - ref_list[k]
            u = -gi * err_sum - (gx0 * x0 + gx1 * x1 + gx2 * x2) - preview[k]
            x0, x1, x2 = (x0 + dt_s * x1 + dt_s * dt_s / 2 * x2 + b0 * u,
                          x1 + dt_s * x2 + b1 * u, x2 + b2 * u)
    return com


def _leg_com_shift(trunk_m, ankle_m, geo: BipedGeometry):
    """Whole-body CoM minus trunk centre (T, 3) for given trunk and ankle positions."""
    shift = np.zeros_like(trunk_m)
    for side_index, side in enumerate(("left", "right")):
        hip_offset = np.asarray(geo.hip_offset_m(side))
        d = ankle_m[:, side_index] - (trunk_m + hip_offset)
        shift += geo.leg_mass_kg * (hip_offset + flat_sole_com_offsets(d, geo))
    return shift / geo.total_mass_kg


@lru_cache(maxsize=8)
def plan_gait(cfg: GaitConfig, duration_s: float, dt_s: float,
              geo: BipedGeometry = DEFAULT_GEOMETRY) -> GaitPlan:
    """Plan the nominal walk over ``duration_s`` (s) at time step ``dt_s`` (s). Cached."""
    t, zmp, ankle, support, weight_left = plan_footsteps_and_zmp(cfg, duration_s, dt_s, geo)
    trunk_z = cfg.hip_height_m + geo.hip_below_trunk_centre_m
    stand = np.array([[0.0, 0.0, trunk_z]])
    true_com_height = float(trunk_z + _leg_com_shift(stand, ankle[:1], geo)[0, 2])
    planner_height = true_com_height * cfg.com_height_scale
    com_xy = lipm_preview_com(zmp, dt_s, planner_height, cfg)
    trunk = np.zeros((t.shape[0], 3))
    trunk[:, :2] = com_xy
    trunk[:, 2] = trunk_z
    for _ in range(4):  # fixed point: whole-body CoM on the planned CoM
        shift = _leg_com_shift(trunk, ankle, geo)
        trunk[:, :2] = com_xy - shift[:, :2]
    com = np.column_stack([com_xy, trunk[:, 2] + _leg_com_shift(trunk, ankle, geo)[:, 2]])
    joints = np.zeros((t.shape[0], 2, 5))
    plane = np.zeros((t.shape[0], 2, 2))
    for side_index, side in enumerate(("left", "right")):
        d = ankle[:, side_index] - (trunk + np.asarray(geo.hip_offset_m(side)))
        joints[:, side_index] = leg_ik(d, geo)
        plane[:, side_index, 0] = d[:, 0]
        plane[:, side_index, 1] = np.sqrt(d[:, 1] ** 2 + d[:, 2] ** 2)
    arrays = [t, zmp, com, trunk, ankle, joints, plane, weight_left]
    for arr in arrays:
        arr.setflags(write=False)
    return GaitPlan(dt_s=dt_s, time_s=t, zmp_desired_m=zmp, com_m=com, trunk_m=trunk,
                    ankle_m=ankle, joints_rad=joints, leg_plane_m=plane,
                    zmp_weight_left=weight_left,
                    com_height_m=planner_height,
                    swing_lever_m=float(cfg.hip_height_m - geo.ankle_height_m))


def swing_joint_targets(plan: GaitPlan, index: int, theta_x_deg: float, theta_y_deg: float,
                        geo: BipedGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Joint targets (2, 5) for sample ``index`` with body-swing corrections (degrees).

    Sign convention: a positive θ swings the trunk toward the **negative** axis: positive θx
    moves it backward (−x), positive θy to the right (−y). The reaction of that swing pushes
    the ZMP toward the positive axis at once, so Table 3's negative feedback (a positive
    Δzmp asks for a negative θ) acts in the stabilising sense. θx moves the trunk
    horizontally by ``swing_lever_m·sin θx`` at constant height, which re-solves hip_pitch,
    knee and ankle_pitch of both legs; θy rotates both legs about their ankle-roll axes
    (hip_roll +θy, ankle_roll −θy: a right-hand roll of the legs about +x).
    Only the sagittal joints depend on θx and only the frontal joints on θy.
    """
    flat = swing_targets_flat(plan.joints_rad[index].reshape(-1).tolist(),
                              plan.leg_plane_m[index].tolist(), plan.swing_lever_m,
                              theta_x_deg, theta_y_deg, geo)
    return np.array(flat).reshape(2, 5)


def swing_targets_flat(joints: list, leg_plane: list, swing_lever_m: float,
                       theta_x_deg: float, theta_y_deg: float,
                       geo: BipedGeometry = DEFAULT_GEOMETRY) -> list[float]:
    """:func:`swing_joint_targets` on plain floats: ``joints`` is one sample's 10 targets
    (left leg's 5, then the right's, in rad), ``leg_plane`` its (2, 2) leg-plane
    coordinates (m); returns the 10 corrected targets (rad). The env's per-step path."""
    q = list(joints)
    l1, l2 = geo.thigh_length_m, geo.shank_length_m
    shift = -swing_lever_m * math.sin(math.radians(theta_x_deg))
    if shift != 0.0:
        for leg in range(2):
            forward = leg_plane[leg][0] - shift
            down = leg_plane[leg][1]
            cos_knee = (forward * forward + down * down - l1 * l1 - l2 * l2) / (2 * l1 * l2)
            knee = math.acos(min(1.0, max(-1.0, cos_knee)))
            pitch = math.atan2(-forward, down) - math.atan2(l2 * math.sin(knee),
                                                             l1 + l2 * math.cos(knee))
            base = 5 * leg
            q[base + 1], q[base + 2], q[base + 3] = pitch, knee, -(pitch + knee)
    if theta_y_deg != 0.0:
        roll = math.radians(theta_y_deg)
        for base in (0, 5):
            q[base] += roll
            q[base + 4] -= roll
    return q
