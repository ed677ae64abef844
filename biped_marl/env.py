"""The two-agent biped balance task as a PettingZoo ``ParallelEnv`` (paper §4, Fig. 7).

This module ties the robot, gait, ZMP and feedback modules together; it holds no physics of
its own. What defines an env is ``env_config.EnvConfig``; the action checks are ``actions``. The user's documentation is docs/environment.md and the
docstring of ``biped_walk_v1``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv


from .actions import checked_action, validated_actions
from .disturbances import DisturbanceConfig, sample_episode
from .env_config import EnvConfig
from .feedback import crisp_feedback, fuzzy_feedback
from .gait import plan_gait, swing_targets_flat
from .reward_tables import SWING_LIMIT_DEG
from .geometry import (DEFAULT_GEOMETRY, GRAVITY_M_S2, JOINTS_PER_LEG, LEG_JOINTS,
                       SIDES)
from .robot import BipedRobot
from .zmp import (ModelZmp, capture_point, cop_xy, feet_loaded, foot_centre, foot_extents,
                  support_box, support_feet)

AGENTS = ("agent_x", "agent_y")
"""agent_x balances the sagittal plane (x), agent_y the frontal plane (y)."""
AGENT_JOINTS = {"agent_x": ("hip_pitch", "knee", "ankle_pitch"),
                "agent_y": ("hip_roll", "ankle_roll")}
"""Each agent's joint set, on both legs (left first)."""
JOINT_OFFSET_LIMIT_DEG = 10.0
"""Box bound of each per-joint offset in ``action_mode="joints"`` (degrees)."""
SIGNAL_TIME_CONSTANT_S = 0.02
"""Low-pass on the measured ZMP error before differencing (sensor anti-alias filter, s)."""
RATE_TIME_CONSTANT_S = 0.05
"""Low-pass on the ZMP error rate Δżmp (s)."""
STATE_SIZE = 16
"""Length of ``state()`` (see its docstring)."""
START_CLEARANCE_M = 0.0005
"""The robot is loaded this far above its planned pose, so the pads start just clear of the
ground (m)."""
SUCCESS_DISTANCE_FRACTION = 0.8
"""A walk succeeds if it lasts max_walk_time_s without a fall and covers this much of the
planned distance."""


class BipedWalkEnv(ParallelEnv):
    """Two balance agents on a walking 12 kg biped. See ``biped_walk_v1`` for the full doc."""

    metadata = {"name": "biped_walk_v1", "render_modes": ["rgb_array", "human"],
                "is_parallelizable": True, "render_fps": 30}

    def __init__(self, config: EnvConfig | None = None, **kwargs) -> None:
        if config is None:
            config = EnvConfig(**kwargs)
        elif kwargs:
            config = replace(config, **kwargs)
        self.config = config
        self.render_mode = config.render_mode
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.geo = DEFAULT_GEOMETRY
        self._substeps = config.physics.physics_hz // config.control_hz
        self.control_dt_s = 1.0 / config.control_hz
        horizon = config.max_walk_time_s + config.gait.preview_s + 1.0
        planner = replace(config.gait, com_height_scale=config.gait.com_height_scale
                          * config.disturbances.planner_com_height_scale)
        self.plan = plan_gait(planner, horizon, config.physics.dt_s, self.geo)
        tau = math.sqrt(self.plan.com_height_m / GRAVITY_M_S2)
        half_length, half_width = self.geo.foot_size_m[0] / 2, self.geo.foot_size_m[1] / 2
        # §5.1: normalise so that ZMP errors lie in [-1, 1]: half the foot (x: length, y:
        # width); a rate crosses that half foot in one LIPM time constant sqrt(z_c / g).
        self.pos_scale_m = {"agent_x": half_length, "agent_y": half_width}
        self.rate_scale_m_s = {a: s / tau for a, s in self.pos_scale_m.items()}
        self.rate_limit_m_s = dict(self.rate_scale_m_s)  # v_u of Eq. 12
        self._plane = {"agent_x": 0, "agent_y": 1}
        self._joint_index = {a: [leg * JOINTS_PER_LEG + LEG_JOINTS.index(j)
                                 for leg in range(len(SIDES))
                                 for j in AGENT_JOINTS[a]] for a in AGENTS}
        self._observation_spaces = {a: self._make_obs_space(a) for a in AGENTS}
        self._action_spaces = {a: self._make_action_space(a) for a in AGENTS}
        self._action_bounds = {a: (float(s.low[0]), float(s.high[0]))
                               for a, s in self._action_spaces.items()}
        self._weight_left = self.plan.zmp_weight_left.tolist()
        self._ankle_xy = self.plan.ankle_m[:, :, :2].tolist()
        self._zmp_desired = self.plan.zmp_desired_m.tolist()
        # plain-float joint targets and leg-plane coordinates at the control samples
        self._control_joints = self.plan.joints_rad[::self._substeps].reshape(
            -1, len(SIDES) * JOINTS_PER_LEG).tolist()
        self._control_leg_plane = self.plan.leg_plane_m[::self._substeps].tolist()
        self.state_space = gymnasium.spaces.Box(-np.inf, np.inf, (STATE_SIZE,), np.float32)
        self._seed_seq = np.random.SeedSequence()
        self.robot: BipedRobot | None = None
        self._ended = True
        self._reset_once = False
        self._last_reading = None

    # ------------------------------------------------------------------ spaces
    def _make_obs_space(self, agent: str) -> gymnasium.spaces.Box:
        if self.config.obs_mode == "paper":
            return gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
        n = 2 + 2 * len(self._joint_index[agent]) + 5 + 2
        low = np.full(n, -np.inf, np.float32)
        high = np.full(n, np.inf, np.float32)
        low[:2], high[:2] = -1.0, 1.0
        low[-2:], high[-2:] = 0.0, 1.0
        return gymnasium.spaces.Box(low, high, (n,), np.float32)

    def _make_action_space(self, agent: str) -> gymnasium.spaces.Box:
        if self.config.action_mode == "swing":
            return gymnasium.spaces.Box(-SWING_LIMIT_DEG, SWING_LIMIT_DEG, (1,), np.float32)
        n = len(self._joint_index[agent])
        return gymnasium.spaces.Box(-JOINT_OFFSET_LIMIT_DEG, JOINT_OFFSET_LIMIT_DEG, (n,),
                                    np.float32)

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        """The agent's observation space (the same object on every call)."""
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        """The agent's action space (the same object on every call)."""
        return self._action_spaces[self._check_agent(agent)]

    def _check_agent(self, agent: str) -> str:
        if agent not in AGENTS:
            raise ValueError(f"unknown agent {agent!r}; expected one of {list(AGENTS)}")
        return agent

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a new walk. The same ``seed`` gives the same disturbances and trajectory.

        ``options={"disturbances": DisturbanceConfig or its dict}`` draws this episode's
        disturbances from other ranges (a training curriculum, say); later resets return to
        the config's. Its ``planner_com_height_scale`` must be the env's: the gait plan is
        fixed per env. Other keys of ``options`` are ignored, as Gymnasium and PettingZoo
        expect of an env that does not know them.
        """
        disturbances = self._episode_ranges(options)
        if seed is not None:
            if not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ValueError(f"reset: seed must be a non-negative int, got {seed!r}")
            seq = np.random.SeedSequence(int(seed))
            disturbance_seq, noise_seq = seq.spawn(2)
            self._seed_seq = seq  # later unseeded resets continue from this seed (Gymnasium)
        else:
            seq = self._seed_seq.spawn(1)[0]
            disturbance_seq, noise_seq = seq.spawn(2)
        self.episode = sample_episode(disturbances,
                                      np.random.default_rng(disturbance_seq),
                                      self.config.max_walk_time_s)
        if self.robot is None:
            self.robot = BipedRobot(self.geo, self.config.physics,
                                    gui=self.render_mode == "human")
        start = self.plan.trunk_m[0] + np.array([0.0, 0.0, START_CLEARANCE_M])
        self.robot.load(self.episode, start, self.plan.joints_rad[0],
                        np.random.default_rng(noise_seq))
        self._model_zmp = ModelZmp(self.control_dt_s, self.episode.gravity_m_s2())
        self._index = 0
        self._start_x = float(self.plan.trunk_m[0, 0])
        self._error = {a: 0.0 for a in AGENTS}
        self._rate = {a: 0.0 for a in AGENTS}
        self._alpha_signal = self.control_dt_s / (SIGNAL_TIME_CONSTANT_S + self.control_dt_s)
        self._alpha_rate = self.control_dt_s / (RATE_TIME_CONSTANT_S + self.control_dt_s)
        self._primed = False
        self._last_flat = self.plan.joints_rad[0].reshape(-1).tolist()
        self._applied = {a: [0.0] * self._action_spaces[a].shape[0] for a in AGENTS}
        tau = self.config.swing_time_constant_s
        self._alpha_swing = 1.0 if tau <= 0 else self.control_dt_s / (tau + self.control_dt_s)
        self.agents = list(AGENTS)
        self._ended = False
        self._reset_once = True
        self._fell = False
        reading = self.robot.read(with_joints=self.config.obs_mode == "full")
        self._last_reading = reading
        self._measure(reading)
        return self._observations(reading), self._infos(reading, {a: 0.0 for a in AGENTS},
                                                         {a: 0.0 for a in AGENTS})

    def _episode_ranges(self, options: dict | None) -> DisturbanceConfig:
        """The disturbance ranges of the next episode (see ``reset``)."""
        if options is None:
            return self.config.disturbances
        if not isinstance(options, dict):
            raise ValueError(f"reset: options must be a dict (or None), got {options!r}")
        ranges = options.get("disturbances", self.config.disturbances)
        if isinstance(ranges, dict):
            ranges = DisturbanceConfig.from_dict(ranges)
        if not isinstance(ranges, DisturbanceConfig):
            raise ValueError(f"reset: options['disturbances'] must be a DisturbanceConfig or "
                             f"its dict, got {type(ranges).__name__}")
        if ranges.planner_com_height_scale != self.config.disturbances.planner_com_height_scale:
            raise ValueError(
                f"reset: options['disturbances'].planner_com_height_scale must be the env's "
                f"({self.config.disturbances.planner_com_height_scale!r}, fixed by its gait "
                f"plan), got {ranges.planner_com_height_scale!r}")
        return ranges

    def step(self, actions: dict):
        """Apply both agents' actions for one control period (1 / control_hz s)."""
        if not self._reset_once:
            raise RuntimeError("step() called before reset(); call reset() first")
        if self._ended:
            raise RuntimeError("step() called after the episode ended (a fall or "
                               "max_walk_time_s); call reset() first")
        commands = self._validated(actions)
        next_index = self._index + self._substeps
        lag = self._alpha_swing
        for agent in AGENTS:
            applied = self._applied[agent]
            self._applied[agent] = [u + lag * (c - u) for u, c in zip(applied, commands[agent])]
        if self.config.action_mode == "swing":
            sample = next_index // self._substeps
            flat = swing_targets_flat(self._control_joints[sample],
                                      self._control_leg_plane[sample], self.plan.swing_lever_m,
                                      self._applied["agent_x"][0], self._applied["agent_y"][0],
                                      self.geo)
        else:
            targets = self.plan.joints_rad[next_index].copy().reshape(-1)
            for agent in AGENTS:
                targets[self._joint_index[agent]] += np.radians(self._applied[agent])
            flat = targets.tolist()
        robot = self.robot
        dt = self.control_dt_s
        velocities = [(q - last) / dt for q, last in zip(flat, self._last_flat)]
        self._last_flat = flat
        robot.send_joint_targets(flat, velocities)
        robot.step(self._substeps)
        self._index = next_index
        reading = robot.read(with_joints=self.config.obs_mode == "full")
        self._last_reading = reading
        fell = robot.fallen(reading)
        if not fell:
            self._measure(reading)
            fell = not all(math.isfinite(v) for v in self._error.values())
        self._fell = fell
        r_crisp, r_fuzzy = self._feedback(fell)
        rewards = r_crisp if self.config.feedback == "crisp" else r_fuzzy
        out_of_time = self.walk_time_s >= self.config.max_walk_time_s - 1e-9
        terminations = {a: fell for a in AGENTS}
        truncations = {a: (out_of_time and not fell) for a in AGENTS}
        observations = self._observations(reading)
        infos = self._infos(reading, r_crisp, r_fuzzy)
        if fell or out_of_time:
            self.agents = []
            self._ended = True
        return observations, rewards, terminations, truncations, infos

    def _validated(self, actions) -> dict:
        return validated_actions(actions, AGENTS, self.validate_action)

    def validate_action(self, agent: str, raw) -> list[float]:
        """One agent's action as plain floats, clipped to its box (degrees).

        ValueError naming the agent and what was expected for ``None``, a non-numeric,
        complex or boolean action, a shape other than the space's (no flattening), and NaN
        or inf. Nothing is applied when it raises.
        """
        space = self._action_spaces[self._check_agent(agent)]
        low, high = self._action_bounds[agent]
        return checked_action(agent, raw, space.shape, low, high, self.config.action_mode)

    # ------------------------------------------------------------------ measuring
    def _measure(self, reading) -> None:
        """Update ZMPs, support area and filtered errors from one reading."""
        forces = reading.foot_forces_n.tolist()
        points = reading.sensor_xy_m.tolist()
        cop = cop_xy(forces, points)
        if cop is not None:
            self.zmp_m = cop
        elif self._index == 0 or not hasattr(self, "zmp_m"):
            self.zmp_m = (reading.com_m[0], reading.com_m[1])
        self.support = support_box(forces, points)
        self.zmp_model_m = self._model_zmp.update(reading.com_m, reading.com_velocity_m_s)
        self.capture_point_m = capture_point(reading.com_m, reading.com_velocity_m_s)
        i = self._index
        w = self._weight_left[i]
        planned = self._ankle_xy[i]
        desired = self._zmp_desired[i]
        left_x, left_y = foot_centre(points, 0)
        right_x, right_y = foot_centre(points, 1)
        self.feet_extent_m = foot_extents(points)
        self.feet_in_support = support_feet(forces)
        self.zmp_desired_m = (
            desired[0] + w * (left_x - planned[0][0]) + (1 - w) * (right_x - planned[1][0]),
            desired[1] + w * (left_y - planned[0][1]) + (1 - w) * (right_y - planned[1][1]))
        a_sig, a_rate, dt = self._alpha_signal, self._alpha_rate, self.control_dt_s
        for agent, axis in self._plane.items():
            raw = self.zmp_m[axis] - self.zmp_desired_m[axis]
            if not self._primed:
                self._error[agent], self._rate[agent] = raw, 0.0
                continue
            previous = self._error[agent]
            error = previous + a_sig * (raw - previous)
            self._error[agent] = error
            self._rate[agent] += a_rate * ((error - previous) / dt - self._rate[agent])
        self._primed = True

    def _feedback(self, fell: bool):
        r_crisp, r_fuzzy = {}, {}
        for agent, axis in self._plane.items():
            if fell:
                r_crisp[agent], r_fuzzy[agent] = -1.0, -1.0
                continue
            low, high = self.support[2 * axis], self.support[2 * axis + 1]
            r_crisp[agent] = crisp_feedback(self.zmp_model_m[axis], low, high,
                                            self._rate[agent], self.rate_limit_m_s[agent])
            r_fuzzy[agent] = fuzzy_feedback(self._error[agent] / self.pos_scale_m[agent],
                                            self._rate[agent] / self.rate_scale_m_s[agent])
        return r_crisp, r_fuzzy

    def _paper_obs(self, agent: str) -> np.ndarray:
        e = self._error[agent] / self.pos_scale_m[agent]
        de = self._rate[agent] / self.rate_scale_m_s[agent]
        if not (math.isfinite(e) and math.isfinite(de)):
            e = de = 0.0
        return np.array([min(1.0, max(-1.0, e)), min(1.0, max(-1.0, de))], np.float32)

    def _observations(self, reading) -> dict:
        obs = {a: self._paper_obs(a) for a in AGENTS}
        if self.config.obs_mode == "paper":
            return obs
        loaded = feet_loaded(reading.foot_forces_n)
        trunk = [reading.trunk_rpy_rad[0], reading.trunk_rpy_rad[1], *reading.trunk_rates_rad_s]
        q = reading.joint_angles_rad.reshape(-1)
        dq = reading.joint_velocities_rad_s.reshape(-1)
        for a in AGENTS:
            idx = self._joint_index[a]
            extra = np.concatenate([q[idx], dq[idx], trunk, loaded.astype(float)])
            obs[a] = np.nan_to_num(np.concatenate([obs[a], extra])).astype(np.float32)
        return obs

    def _infos(self, reading, r_crisp: dict, r_fuzzy: dict) -> dict:
        distance = float(reading.trunk_m[0] - self._start_x)
        if not math.isfinite(distance):
            distance = 0.0
        planned = self.plan.planned_distance_m(self._index)
        forces = reading.foot_forces_n.copy()
        infos = {}
        for agent, axis in self._plane.items():
            infos[agent] = {
                "walk_time_s": self.walk_time_s,
                "distance_m": distance,
                "planned_distance_m": planned,
                "zmp_m": float(self.zmp_m[axis]),
                "zmp_desired_m": float(self.zmp_desired_m[axis]),
                "zmp_model_m": float(self.zmp_model_m[axis]),
                "support_m": (None if math.isnan(self.support[2 * axis]) else
                              (float(self.support[2 * axis]), float(self.support[2 * axis + 1]))),
                "capture_point_m": float(self.capture_point_m[axis]),
                "feet_extent_m": self.feet_extent_m[axis],
                "feet_in_support": self.feet_in_support,
                "zmp_error_m": self._error[agent],
                "zmp_error_rate_m_s": self._rate[agent],
                "r_crisp": r_crisp[agent],
                "r_fuzzy": r_fuzzy[agent],
                "fell": self._fell,
                "success": self._success(distance, planned),
                "foot_forces_n": forces,
            }
        return infos

    def _success(self, distance: float, planned: float) -> bool:
        return (not self._fell and self.walk_time_s >= self.config.max_walk_time_s - 1e-9
                and distance >= SUCCESS_DISTANCE_FRACTION * planned)

    @property
    def walk_time_s(self) -> float:
        """Simulated time since reset (s)."""
        return self._index * self.config.physics.dt_s

    # ------------------------------------------------------------------ extras
    def state(self) -> np.ndarray:
        """Global state (16,) float32 for centralised learners: both agents' paper observations,
        trunk roll and pitch (rad) and rates (rad/s), CoM velocity x, y (m/s) and height (m),
        sin and cos of the gait phase, and whether each foot is loaded."""
        if self._last_reading is None:
            raise RuntimeError("state() needs a reset() first")
        r = self._last_reading  # no new reading: state() draws no sensor noise
        phase = 2 * math.pi * (self.walk_time_s % self.config.gait.step_period_s) \
            / self.config.gait.step_period_s
        loaded = feet_loaded(r.foot_forces_n)
        values = [*self._paper_obs("agent_x"), *self._paper_obs("agent_y"),
                  r.trunk_rpy_rad[0], r.trunk_rpy_rad[1], *r.trunk_rates_rad_s,
                  r.com_velocity_m_s[0], r.com_velocity_m_s[1], r.com_m[2],
                  math.sin(phase), math.cos(phase), *loaded.astype(float)]
        return np.nan_to_num(np.array(values, dtype=np.float32))

    def render(self):
        """An RGB frame (H×W×3 uint8) in "rgb_array" mode; None otherwise."""
        if self.render_mode == "rgb_array":
            if self.robot is None or self.robot.body < 0:
                raise RuntimeError("render() needs a reset() first")
            return self.robot.render()
        return None

    def close(self) -> None:
        """Disconnect this env's pybullet client."""
        if self.robot is not None:
            self.robot.close()
            self.robot = None
        self.agents = []
        self._ended = True

    def __getstate__(self):
        return {"config": self.config}

    def __setstate__(self, state) -> None:
        self.__init__(state["config"])

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass
