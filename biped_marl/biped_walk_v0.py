"""biped_walk_v0: two balance agents on a walking 12 kg pybullet biped (paper §4–5).

| | |
|---|---|
| agents | ``agent_x`` (sagittal: hip_pitch, knee, ankle_pitch of both legs), ``agent_y`` (frontal: hip_roll, ankle_roll of both legs) |
| observation, ``obs_mode="paper"`` | Box(-1, 1, (2,), float32): [Δzmp / pos_scale, Δżmp / rate_scale] in the agent's plane |
| observation, ``obs_mode="full"`` | the two above, then the agent's joint angles (rad) and velocities (rad/s), trunk roll, pitch (rad) and rates (rad/s), left/right foot loaded |
| action, ``action_mode="swing"`` | Box(-10, 10, (1,), float32): body-swing angle θ in degrees |
| action, ``action_mode="joints"`` | Box(-10, 10, (n,), float32): per-joint offsets in degrees (x: 6, y: 4; left leg first) |
| reward, ``feedback`` | ``"crisp"`` Eq. 12 (0 or −1) or ``"fuzzy"`` Table 4 (in [−1, 1]), each agent in its own plane |
| state | Box(16,) float32 (``state()``), for centralised learners |

Keyword arguments (all of ``EnvConfig``): ``obs_mode``, ``action_mode``, ``feedback``,
``disturbances`` (a ``DisturbanceConfig``; default: the calibrated task), ``control_hz``
(default 60), ``max_walk_time_s`` (default 120), ``render_mode`` (``"rgb_array"`` or
``"human"``), ``gait``, ``physics``, ``swing_time_constant_s``.

Scales (fixed physically, §5.1): pos_scale is half the foot's length (x, 0.09 m) or width
(y, 0.05 m); rate_scale is pos_scale over the LIPM time constant sqrt(z_c / g); Eq. 12's
v_u equals rate_scale. Finite actions outside the box are clipped to it.

Episode end: termination on a fall (trunk below 0.40 m, tilt past 40°, a non-foot link on
the ground, or a NaN state); truncation at ``max_walk_time_s``. ``info["success"]`` is
True when the walk reached ``max_walk_time_s`` without a fall and covered ≥ 80 % of the
planned distance.

Version history: v0, the first release.
"""

from __future__ import annotations

from pettingzoo.utils.conversions import parallel_to_aec

from .env import BipedWalkEnv


def raw_env(**kwargs) -> BipedWalkEnv:
    """The ParallelEnv itself."""
    return BipedWalkEnv(**kwargs)


def parallel_env(**kwargs) -> BipedWalkEnv:
    """The ParallelEnv (PettingZoo's usual entry point)."""
    return BipedWalkEnv(**kwargs)


def env(**kwargs):
    """The AEC version, through PettingZoo's parallel-to-AEC conversion."""
    return parallel_to_aec(BipedWalkEnv(**kwargs))
