"""biped_walk_v1: two balance agents on a walking 12 kg pybullet biped (paper §4–5).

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
(default 60), ``max_walk_time_s`` (default 120, at most 600), ``render_mode``
(``"rgb_array"`` or ``"human"``), ``gait``, ``physics``, ``swing_time_constant_s``.

Scales (fixed physically, §5.1): pos_scale is half the foot's length (x, 0.09 m) or width
(y, 0.05 m); rate_scale is pos_scale over the LIPM time constant sqrt(z_c / g); Eq. 12's
v_u equals rate_scale. Finite actions outside the box are clipped to it.

Episode end: termination on a fall (trunk below 0.40 m or 0.3 m above standing, tilt past
40°, a non-foot link on the ground, or a NaN state); truncation at ``max_walk_time_s``.
``info["success"]`` is True when the walk reached ``max_walk_time_s`` without a fall and
covered ≥ 80 % of the planned distance.

Entry points, as PettingZoo ships them: ``parallel_env()`` (the ParallelEnv), ``raw_env()``
(the raw AEC env) and ``env()`` (the AEC env in PettingZoo's order-enforcing wrapper).

Version history:
- v1: ``reset(seed=s)`` then ``reset()`` is reproducible; ``state()`` has no side effects (it
  uses the last reading and draws no sensor noise); actions need their space's exact shape
  and a real dtype (no flattening; ``None``, strings, complex and bool are refused, each
  naming the agent); ``step()`` before ``reset()`` says so; an empty support area is
  ``info["support_m"] = None`` (was NaN); ``raw_env()`` is the raw AEC env, and the AEC form
  survives a rejected action; a trunk thrown 0.3 m up is a fall; walks are capped at 600 s;
  the gait plan's bits no longer depend on the CPU's SIMD level.
- v0: the first release.
"""

from __future__ import annotations

from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .env import BipedWalkEnv


class BipedWalkAEC(parallel_to_aec_wrapper):
    """The raw AEC form: PettingZoo's parallel-to-AEC conversion, with each action checked
    as it is given, so that a rejected action is never stored and the episode goes on."""

    def step(self, action) -> None:
        agent = self.agent_selection
        if not (self.terminations.get(agent) or self.truncations.get(agent)):
            self.env.validate_action(agent, action)
        super().step(action)


def parallel_env(**kwargs) -> BipedWalkEnv:
    """The ParallelEnv (PettingZoo's usual entry point for simultaneous agents)."""
    return BipedWalkEnv(**kwargs)


def raw_env(**kwargs) -> BipedWalkAEC:
    """The raw AEC env, without wrappers."""
    return BipedWalkAEC(BipedWalkEnv(**kwargs))


def env(**kwargs) -> OrderEnforcingWrapper:
    """The AEC env in PettingZoo's order-enforcing wrapper."""
    return OrderEnforcingWrapper(raw_env(**kwargs))
