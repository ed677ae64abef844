"""The GA + TD training loop (and the online FRL loop), driving the worker pool.

**A generation** (GA types): the two independent populations are paired by index; pair i
walks from ``reset(seed(run, g, i))`` for the window W with frozen critics and gets one
fitness per agent (``workers.evaluation``). Then each critic learns by TD from the
transitions in index order, and each GA breeds.

**An iteration** (the paper's "attempt to walk until failure", §5.3): after each generation
the champion (max-fitness agent_x genome with max-fitness agent_y genome) walks from reset
until a fall or ``max_walk_time_s``; the critics may learn from it too. Success is the env's.
FRL types run one online trial per iteration instead.

Seeds are derived on the driver: resets from (run seed, generation, pair index), each GA
stream and critic initialisation from (run seed, agent). Results never depend on which
worker ran what.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from biped_marl import fixed_order
from agents.agent_types import (actor_from_genome, initial_actor, initial_critic, initial_ga)
from agents.critics import critic_from_dict
from agents.ga import RealCodedGA

from . import artifacts
from .config import TrainConfig
from .evaluation import AGENTS
from .pool import WorkerPool

_RESET, _CHAMPION, _GA, _CRITIC, _HELD_OUT, _SAM, _ACTOR = range(7)


def derived_seed(*key: int) -> int:
    """A 32-bit seed from a tuple of non-negative integers (SeedSequence entropy)."""
    return int(np.random.SeedSequence(list(key)).generate_state(1)[0])


def agent_rng(run_seed: int, purpose: int, agent_index: int) -> np.random.Generator:
    """The Generator of one (run seed, purpose, agent) stream."""
    return np.random.default_rng(np.random.SeedSequence([run_seed, purpose, agent_index]))


@dataclass
class RunState:
    """Everything a checkpoint holds."""

    generation: int = 0
    ga: dict = field(default_factory=dict)
    critics: dict = field(default_factory=dict)
    learners: dict = field(default_factory=dict)
    rows: list = field(default_factory=list)
    timings: list = field(default_factory=list)
    sim_seconds: float = 0.0
    episodes: int = 0
    first_success: int | None = None
    champion: dict = field(default_factory=dict)


class Trainer:
    """Runs one TrainConfig on a WorkerPool and writes its outputs."""

    def __init__(self, config: TrainConfig, pool: WorkerPool, progress: bool = True) -> None:
        self.config = config
        self.pool = pool
        self.type = config.agent_type
        self.out = Path(config.out)
        self.progress = progress
        self.control_hz = config.control_hz

    # ------------------------------------------------------------------ state
    def _initial_state(self) -> RunState:
        cfg, state = self.config, RunState()
        for k, agent in enumerate(AGENTS):
            critic = initial_critic(self.type, agent_rng(cfg.seed, _CRITIC, k))
            state.critics[agent] = critic.to_dict()
            if self.type.learning == "ga":
                ga = initial_ga(self.type, cfg.ga_config(), agent_rng(cfg.seed, _GA, k))
                state.ga[agent] = ga.to_dict()
                state.champion[agent] = ga.population[0].copy()
            else:
                actor = initial_actor(self.type, agent_rng(cfg.seed, _ACTOR, k))
                state.learners[agent] = {"actor": actor.to_dict(), "critic": critic.to_dict(),
                                         "learning_rate": cfg.frl_learning_rate}
                state.champion[agent] = actor.genome()
        return state

    def _exports(self, state: RunState) -> dict:
        out = {}
        for agent in AGENTS:
            if self.type.learning == "ga":
                actor = actor_from_genome(self.type.actor, state.champion[agent])
                critic = critic_from_dict(state.critics[agent])
            else:
                actor = actor_from_genome(self.type.actor,
                                          state.learners[agent]["actor"]["genome"])
                critic = critic_from_dict(state.learners[agent]["critic"])
            out[agent] = {"actor": actor.export(), "critic": critic.export()}
        return out

    # ------------------------------------------------------------------ running
    def run(self, resume: bool = False) -> dict:
        """Train until success or ``max_generations``; return the summary."""
        cfg = self.config
        self.out.mkdir(parents=True, exist_ok=True)
        checkpoint = self.out / "checkpoint.pkl"
        previous = artifacts.read_config(self.out)
        if resume and checkpoint.exists():
            kept = cfg.result_affecting()
            if previous is None or {k: previous.get(k) for k in kept} != kept:
                changed = sorted(k for k in kept
                                 if previous is None or previous.get(k) != kept[k])
                raise ValueError(f"--resume refused: the config differs from the stopped run "
                                 f"in {changed}; use the same options or a new --out")
            state = artifacts.load_checkpoint(checkpoint)
        else:
            state = self._initial_state()
            artifacts.write_config(self.out, cfg.to_dict(), self.pool.worker_platforms())
            artifacts.write_exports(self.out / "export_initial.npz", self._exports(state))
        started = time.perf_counter()
        done_before = state.generation
        while state.generation < cfg.max_generations and not (
                cfg.stop_on_success and state.first_success is not None):
            t0 = time.perf_counter()
            if self.type.learning == "ga":
                timing = self._ga_iteration(state)
            else:
                timing = self._frl_iteration(state)
            timing["total_s"] = time.perf_counter() - t0
            state.timings.append({"generation": state.generation, **timing})
            state.generation += 1
            artifacts.save_checkpoint(checkpoint, state)
            self._write_tables(state)
            self._report(state, started, done_before)
        return self._finish(state)

    def _ga_iteration(self, state: RunState) -> dict:
        cfg, g = self.config, state.generation
        gas = {a: RealCodedGA.from_dict(cfg.ga_config(), state.ga[a]) for a in AGENTS}
        pops = {a: gas[a].ask() for a in AGENTS}
        tasks = [("rollout", {"actor_kind": self.type.actor,
                              "genomes": {a: pops[a][i] for a in AGENTS},
                              "critics": state.critics, "seed": derived_seed(cfg.seed, _RESET, g, i),
                              "max_time_s": cfg.window_s, "index": i})
                 for i in range(cfg.population)]
        t0 = time.perf_counter()
        results = self.pool.map(tasks)
        rollout_s = time.perf_counter() - t0
        if [r.index for r in results] != list(range(cfg.population)):
            raise RuntimeError("pool returned results out of order")
        fitness = {a: np.array([r.agents[a].fitness for r in results]) for a in AGENTS}
        t0 = time.perf_counter()
        critics = {a: critic_from_dict(state.critics[a]) for a in AGENTS}
        for r in results:  # index order
            for a in AGENTS:
                self._learn(critics[a], r.agents[a].transitions)
        critic_s = time.perf_counter() - t0
        champion = {a: pops[a][int(np.argmax(fitness[a]))].copy() for a in AGENTS}
        seeds = [derived_seed(cfg.seed, _CHAMPION, g)] + [
            derived_seed(cfg.seed, _CHAMPION, g, k) for k in range(1, cfg.success_trials)]
        t0 = time.perf_counter()
        trials = self.pool.map([("rollout", {
            "actor_kind": self.type.actor, "genomes": champion,
            "critics": {a: critics[a].to_dict() for a in AGENTS}, "seed": seed,
            "max_time_s": cfg.max_walk_time_s, "record": k == 0, "index": k})
            for k, seed in enumerate(seeds)])
        champion_s = time.perf_counter() - t0
        if cfg.critics_learn_from_champion:
            for trial in trials:
                for a in AGENTS:
                    self._learn(critics[a], trial.agents[a].transitions)
        t0 = time.perf_counter()
        for a in AGENTS:
            gas[a].tell(fitness[a])
            state.ga[a] = gas[a].to_dict()
            state.critics[a] = critics[a].to_dict()
        ga_s = time.perf_counter() - t0
        state.champion = champion
        state.sim_seconds += (sum(r.steps for r in results + trials)) / self.control_hz
        state.episodes += len(results) + len(trials)
        self._log_row(state, fitness, trials[0], sum(t.success for t in trials), len(trials))
        compute = sum(r.compute_s for r in results)
        return {"rollout_s": rollout_s, "rollout_compute_s": compute,
                "critic_update_s": critic_s, "champion_s": champion_s, "ga_s": ga_s}

    def _frl_iteration(self, state: RunState) -> dict:
        cfg, k = self.config, state.generation
        sam_seeds = {a: derived_seed(cfg.seed, _SAM, i, k) for i, a in enumerate(AGENTS)}
        t0 = time.perf_counter()
        trial, learners = self.pool.map([("frl_trial", {
            "actor_kind": self.type.actor, "learners": state.learners,
            "seed": derived_seed(cfg.seed, _CHAMPION, k), "max_time_s": cfg.max_walk_time_s,
            "sam_seeds": sam_seeds, "record": True})])[0]
        state.learners = learners
        state.champion = {a: learners[a]["actor"]["genome"] for a in AGENTS}
        state.critics = {a: learners[a]["critic"] for a in AGENTS}
        state.sim_seconds += trial.steps / self.control_hz
        state.episodes += 1
        fitness = {a: np.array([1.0 / (trial.agents[a].mean_abs_r_hat + 1e-3)]) for a in AGENTS}
        self._log_row(state, fitness, trial, int(trial.success), 1)
        return {"rollout_s": time.perf_counter() - t0, "critic_update_s": 0.0,
                "champion_s": 0.0, "ga_s": 0.0}

    @staticmethod
    def _learn(critic, transitions: dict) -> None:
        x, r, x_next, failed = (transitions["x"], transitions["r"], transitions["x_next"],
                                transitions["failed"])
        for k in range(len(r)):
            critic.update(x[k], float(r[k]), x_next[k], start=False, failed=bool(failed[k]))

    def _log_row(self, state: RunState, fitness: dict, trial, successes: int,
                 trials: int) -> None:
        iteration = state.generation + 1
        success = successes == trials
        state.rows.append({
            "generation": iteration,
            "best_fitness_x": float(fitness["agent_x"].max()),
            "best_fitness_y": float(fitness["agent_y"].max()),
            "mean_fitness_x": fixed_order.mean(fitness["agent_x"]),
            "mean_fitness_y": fixed_order.mean(fitness["agent_y"]),
            "champion_walk_time_s": trial.walk_time_s, "champion_distance_m": trial.distance_m,
            "champion_planned_distance_m": trial.planned_distance_m,
            "champion_fell": trial.fell, "sim_seconds_total": state.sim_seconds,
            "episodes_total": state.episodes, "champion_successes": successes,
            "success": success})
        artifacts.write_trace(self.out / "zmp_last.csv", trial.trace)
        if success and state.first_success is None:
            state.first_success = iteration
            artifacts.write_trace(self.out / "zmp_first_success.csv", trial.trace)

    def _write_tables(self, state: RunState) -> None:
        artifacts.write_table(self.out / "generations.csv", state.rows,
                              artifacts.GENERATION_COLUMNS)
        artifacts.write_table(self.out / "timings.csv", state.timings)

    def _report(self, state: RunState, started: float, done_before: int) -> None:
        if not self.progress:
            return
        row = state.rows[-1]
        done = state.generation - done_before
        per = (time.perf_counter() - started) / max(done, 1)
        eta = per * (self.config.max_generations - state.generation)
        width = 20
        filled = int(width * state.generation / self.config.max_generations)
        print(f"\r[{'#' * filled}{'.' * (width - filled)}] gen {state.generation}/"
              f"{self.config.max_generations}  best fit x {row['best_fitness_x']:.3g} "
              f"y {row['best_fitness_y']:.3g}  champion {row['champion_walk_time_s']:.1f} s  "
              f"ETA ≤ {eta:.0f} s", end="", file=sys.stderr, flush=True)

    def _finish(self, state: RunState) -> dict:
        cfg = self.config
        if self.progress:
            print(file=sys.stderr)
        artifacts.write_exports(self.out / "export_final.npz", self._exports(state))
        policy = {"agent": cfg.agent, "actor_kind": self.type.actor,
                  "agents": {a: {"genome": np.asarray(state.champion[a])} for a in AGENTS},
                  "critics": state.critics, "env": cfg.env_config_dict()}
        artifacts.write_policy(self.out / "policy.json", policy)
        held_out = evaluate_policy(self.pool, policy, cfg.seed, cfg.held_out_seeds,
                                   cfg.max_walk_time_s)
        artifacts.write_table(self.out / "held_out.csv",
                              [{k: v for k, v in r.items() if k != "trace"} for r in held_out])
        success_rate = fixed_order.mean([r["success"] for r in held_out])
        summary = {"agent": cfg.agent, "iterations": state.generation,
                   "iterations_to_success": state.first_success,
                   "held_out_success_rate": success_rate,
                   "sim_seconds_total": state.sim_seconds, "episodes_total": state.episodes}
        (self.out / "summary.json").write_text(json.dumps(summary, indent=2))
        return summary


def held_out_seeds(run_seed: int, count: int) -> list[int]:
    """The run's held-out reset seeds, disjoint in derivation from training resets."""
    return [derived_seed(run_seed, _HELD_OUT, k) for k in range(count)]


def evaluate_policy(pool: WorkerPool, policy: dict, run_seed: int, count: int,
                    max_time_s: float, record: bool = False) -> list[dict]:
    """Walk a policy deterministically on ``count`` held-out seeds; one row per seed."""
    seeds = held_out_seeds(run_seed, count)
    genomes = {a: np.asarray(policy["agents"][a]["genome"]) for a in AGENTS}
    results = pool.map([("rollout", {"actor_kind": policy["actor_kind"], "genomes": genomes,
                                     "critics": policy["critics"], "seed": s,
                                     "max_time_s": max_time_s, "index": k, "record": record})
                        for k, s in enumerate(seeds)])
    return [{"seed": s, "walk_time_s": r.walk_time_s, "distance_m": r.distance_m,
             "planned_distance_m": r.planned_distance_m, "fell": r.fell,
             "success": r.success, "trace": r.trace} for s, r in zip(seeds, results)]
