"""Balance quality, measured in one place: chatter, ZMP tracking error and action smoothness.

Every rollout carries a :class:`QualityMeter`; the held-out evaluation, the push-recovery
benchmark and the learning tables read its figures, so all of them mean the same thing:

- **chatter** (per plane): the share of control steps whose measured ZMP moves more than
  ``CHATTER_JUMP_M`` from the previous step's, the heel-to-toe (or edge-to-edge) jumps of a
  controller that bangs between the support limits;
- **RMS ZMP tracking error** (per plane): √(mean (measured − desired ZMP)²), m;
- **smoothness** of the body-swing command θ (per plane): the amplitude-weighted mean
  frequency of its spectrum, Σ Mᵢ·fᵢ / Σ Mᵢ over the non-zero frequencies of the walk's
  (mean-removed) command, in Hz; the Sm of CAPS (Mysore et al., ICRA 2021) up to its
  normalisation. A constant command scores 0; a smooth law a few tenths of a Hz.
- **outer capture-point margin** (frontal plane only): how far the capture point
  ξ = c + ċ/ω lies inside the *outer* edge of the feet in support, the stance foot's edge
  away from the other foot in single support (the nearer outer edge in double support), m;
  negative once ξ has left the stance foot outward, where no planned step can catch it (the
  held-out falls follow a side push toward the downhill side,
  ``docs/experiments/balance-quality.md``). Inward, ξ leaving the stance foot toward the
  next step is walking, not a fall. A walk's figures are its smallest margin and its mean
  margin over the steps with a foot in support (``MARGIN_COLUMNS``; not among the held-out
  tables' ``QUALITY_COLUMNS``). In the sagittal plane ξ runs ahead of the toe at every
  step, so no outer edge is defined there.
"""

from __future__ import annotations

import math

import numpy as np

CHATTER_JUMP_M = 0.04
"""A control step *chatters* in a plane when the measured ZMP there moves more than this (m)."""
SMOOTH_CHATTER_SHARE = 0.25
"""A walk is *smooth* in a plane when at most this share of its control steps chatter there:
the robust protocol's smooth windows (ranking "smooth") and smooth champion."""
SMOOTH_GRADE_SHARES = (0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95)
"""Chatter levels of the graded smoothness of a window (ranking "graded"): a survived window
scores one for each level its chatter share stays at or under, 0 (chattering on more than
95 % of the steps) to 8 (smooth: at most SMOOTH_CHATTER_SHARE)."""
TRACKING_GRADE_RMS_M = tuple(round(0.030 + 0.005 * i, 3) for i in range(15))
"""RMS ZMP error levels of the tracking grade of a window (ranking "graded-tracking"), m:
3.0 to 10.0 cm in steps of 0.5 cm. A survived window scores one for each level its RMS error
in the agent's plane stays at or under, 0 (more than 10 cm) to 15 (at most 3 cm); the steps
are coarse enough that genomes alike in tracking tie, and the critic decides between them."""
MARGIN_GRADE_LEVELS_M = tuple(round(-0.010 + 0.005 * i, 3) for i in range(13))
"""Outer capture-point margin levels of the margin grade of a window (ranking
"graded-margin"), m: −1.0 to 5.0 cm in steps of 0.5 cm. A survived window scores one for each
level its smallest frontal margin reaches, 0 (below −1 cm) to 13 (5 cm or more). On run seed
0's held-out walks the floor champion of gafrl-b keeps a smallest margin 0.19 cm below its
start's, and falls on five seeds where the start's came down to 2.0–3.1 cm
(``experiments/capture_margin.py``); the steps are coarse enough that genomes alike in
margin tie and the smoothness and tracking grades decide between them."""
MARGIN_CAP_M = 0.030
"""The margin above which ranking "graded-margin-capped" no longer tells windows apart (m):
its grade counts only the MARGIN_GRADE_LEVELS_M at or under this, −1.0 to 3.0 cm (9 levels), so
the margin ranks only the windows whose capture point comes near the outer edges and the
smoothness and tracking grades rank the rest. On run seed 1's training windows (generations
0–9, ``experiments/window_margins.py``) 3.0 cm is about the 10th percentile of the start's
and the law's smallest margins; the median window keeps 4.0 cm."""
PLANES = ("x", "y")
"""The two planes, in the agents' order (agent_x: sagittal x, agent_y: frontal y)."""


def smoothness_hz(commands: list[float] | np.ndarray, control_hz: float) -> float:
    """Amplitude-weighted mean frequency (Hz) of a command sequence sampled at ``control_hz``.

    The mean is removed first and the zero-frequency bin left out, so a constant offset
    does not count as smooth; fewer than 4 samples, or a constant sequence, give 0.0.
    """
    if control_hz <= 0 or not math.isfinite(control_hz):
        raise ValueError(f"control_hz must be a finite number > 0 (Hz), got {control_hz!r}")
    theta = np.asarray(commands, dtype=np.float64)
    if theta.ndim != 1:
        raise ValueError(f"commands must be one sequence, got shape {theta.shape}")
    if theta.size < 4:
        return 0.0
    amplitude = np.abs(np.fft.rfft(theta - math.fsum(theta.tolist()) / theta.size))[1:]
    total = math.fsum(amplitude.tolist())
    if total <= 0.0:
        return 0.0
    frequency = np.fft.rfftfreq(theta.size, d=1.0 / control_hz)[1:]
    return math.fsum((amplitude * frequency).tolist()) / total


def outer_margin_m(info: dict) -> float:
    """The capture point's distance (m) inside the outer edge of the feet in support, in the
    plane of an agent's ``info`` (the env's infos): in single support the stance foot's edge
    away from the other foot, in double support the nearer of the two feet's outer edges
    (each foot's edge its sensors' extent, loaded or not); NaN while no foot is in support."""
    xi = info["capture_point_m"]
    in_support = info["feet_in_support"]
    if not any(in_support) or not math.isfinite(xi):
        return math.nan
    extents = info["feet_extent_m"]
    margins = []
    for foot, other in ((0, 1), (1, 0)):
        if in_support[foot]:
            low, high = extents[foot]
            outward = (low + high) > sum(extents[other])  # this foot lies on the high side
            margins.append(high - xi if outward else xi - low)
    return min(margins)


class QualityMeter:
    """Accumulates one walk's quality figures, one control step at a time.

    ``step(infos, commands)`` takes the env's infos after a step and the two agents' commands
    θ (degrees) of that step; ``figures(control_hz)`` gives the per-plane results.
    """

    def __init__(self, infos: dict) -> None:
        self._last = [infos["agent_x"]["zmp_m"], infos["agent_y"]["zmp_m"]]
        self.chatter_steps = [0, 0]
        self.sq_error_m2 = [0.0, 0.0]
        self.commands: list[list[float]] = [[], []]
        self.steps = 0
        self.margin_min_m = math.inf
        self.margin_sum_m = 0.0
        self.margin_steps = 0

    def step(self, infos: dict, commands: tuple[float, float]) -> None:
        """Count one control step."""
        for p, agent in enumerate(("agent_x", "agent_y")):
            info = infos[agent]
            zmp = info["zmp_m"]
            self.chatter_steps[p] += abs(zmp - self._last[p]) > CHATTER_JUMP_M
            self._last[p] = zmp
            self.sq_error_m2[p] += (zmp - info["zmp_desired_m"]) ** 2
            self.commands[p].append(float(commands[p]))
        margin = outer_margin_m(infos["agent_y"])
        if math.isfinite(margin):
            self.margin_min_m = min(self.margin_min_m, margin)
            self.margin_sum_m += margin
            self.margin_steps += 1
        self.steps += 1

    def figures(self, control_hz: float) -> dict:
        """Per-plane chatter share, RMS error (m) and smoothness (Hz) of the walk so far."""
        n = max(self.steps, 1)
        out = {}
        for p, plane in enumerate(PLANES):
            out[f"chatter_{plane}_share"] = self.chatter_steps[p] / n
            out[f"zmp_rms_{plane}_m"] = math.sqrt(self.sq_error_m2[p] / n)
            out[f"smoothness_{plane}_hz"] = smoothness_hz(self.commands[p], control_hz)
        counted = self.margin_steps > 0
        out["outer_margin_y_min_m"] = self.margin_min_m if counted else math.nan
        out["outer_margin_y_mean_m"] = self.margin_sum_m / self.margin_steps if counted \
            else math.nan
        return out


QUALITY_COLUMNS = tuple(f"{name}_{plane}_{unit}" for name, unit in
                        (("chatter", "share"), ("zmp_rms", "m"), ("smoothness", "hz"))
                        for plane in PLANES)
"""The per-walk quality columns of held-out tables, in order."""
MARGIN_COLUMNS = ("outer_margin_y_min_m", "outer_margin_y_mean_m")
"""The per-walk outer capture-point margin figures (m): the walk's smallest and its mean."""


def pooled(rows: list[dict]) -> dict:
    """Quality figures of many walks, each step weighted alike: chatter and smoothness
    step-weighted means, RMS errors pooled over every step. Rows missing a figure (tables
    written before it was measured) give NaN for it."""
    from biped_marl import fixed_order

    steps = [max(int(r["steps"]), 1) for r in rows]
    total = max(fixed_order.fsum(steps), 1)
    out = {}
    for column in QUALITY_COLUMNS:
        values = [r.get(column) for r in rows]
        if not rows or any(v is None or (isinstance(v, float) and math.isnan(v))
                           for v in values):
            out[column] = math.nan
        elif column.startswith("zmp_rms"):
            out[column] = math.sqrt(fixed_order.fsum(
                [v * v * s for v, s in zip(values, steps)]) / total)
        else:
            out[column] = fixed_order.fsum([v * s for v, s in zip(values, steps)]) / total
    return out
