"""The GA + TD training loop (and the online FRL loop), driving the worker pool.

**A generation** (GA types): each GA asks for its population; the run's fitness protocol
(``workers.training.protocols``: ``robust`` or ``paper``) runs the rollouts, scores every genome for
each agent, lets the critics learn by TD, and picks the champion pair; then each GA is told
the fitness and breeds. An iteration of the paper (§5.3) is one generation.

FRL types run one online trial per iteration instead (``paper`` protocol only).

A run stops at its first success (if ``stop_on_success``), after ``max_generations``, or
when it has simulated ``max_sim_seconds``. It ends with the held-out evaluation
(``workers.evaluation.held_out``). Seeds are derived on the driver (``workers.evaluation.seeds``); results never
depend on which worker ran what.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import (actor_from_genome, initial_actor, initial_critic,
                                           initial_search, search_from_dict,
                                           shrunk_toward_start, start_genome)
from biped_marl.agents.critics import critic_from_dict

from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.training import curve
from biped_marl.workers.training.config import TrainConfig
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.held_out import REFERENCES, evaluate_policy, reference_rows, summarise
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.progress import ProgressLine
from biped_marl.workers.evaluation.artifacts import atomic_write
from biped_marl.workers.evaluation.tasks import task_key
from biped_marl.workers.training.run_folder import HELD_OUT_TIMING, RunFolder
from biped_marl.workers.training.protocols import GenerationContext, get_protocol
from biped_marl.workers.training.paper_protocol import FRL_LEARNING_RATE
from biped_marl.workers.evaluation.seeds import ACTOR as _ACTOR, CHAMPION as _CHAMPION, CRITIC as _CRITIC, GA as _GA
from biped_marl.workers.evaluation.seeds import SAM as _SAM, agent_rng, derived_seed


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
    memory: dict = field(default_factory=dict)
    """The protocol's own state (the robust protocol's validation cache)."""
    sim_seconds_to_success: float | None = None
    curve: list | None = field(default_factory=list)
    """The learning curve's champion snapshots (``workers.training.curve``); None for a run whose
    checkpoint predates them (it gets no curve) and for the paper protocol."""


class Trainer:
    """Runs one TrainConfig on a WorkerPool and writes its outputs."""

    def __init__(self, config: TrainConfig, pool: WorkerPool, progress: bool = True,
                 loggers: list | None = None,
                 curve_points_s: tuple[float, ...] = curve.CURVE_POINTS_S) -> None:
        """``progress``: the CLI's progress line on stderr; ``loggers``: more loggers
        (``workers.training.progress.Logger``), called after every generation and at the end;
        ``curve_points_s``: the learning curve's points before the end (s,
        ``workers.training.curve``)."""
        self.config = config
        self.curve_points_s = tuple(curve_points_s)
        self.pool = pool
        self.type = config.agent_spec
        self.actor_kind = config.actor_kind
        self.out = Path(config.out)
        self.loggers = list(loggers or []) + ([ProgressLine(pool)] if progress else [])
        self.control_hz = config.control_hz
        self.protocol = get_protocol(config.protocol)
        self._ahead: dict = {}  # the last generation's results of the next one's tasks
        self._learning_ahead = None  # the last generation's learner of the next one's windows
        self._used_ahead = 0  # tasks of this generation that the last one computed ahead
        self.wall_split: dict = {}
        """Wall time (s) of this process's run: generations, checkpoint and tables, final
        held-out evaluation (for benchmarks/training_throughput.py; never written)."""

    # ------------------------------------------------------------------ state
    def _initial_state(self) -> RunState:
        cfg, state = self.config, RunState()
        for k, agent in enumerate(AGENTS):
            critic = initial_critic(self.type, agent_rng(cfg.seed, _CRITIC, k))
            state.critics[agent] = critic.to_dict()
            if self.type.learning == "ga":
                ga = initial_search(self.type, cfg.ga_config(), agent_rng(cfg.seed, _GA, k),
                                    cfg.start)
                state.ga[agent] = ga.to_dict()
                state.champion[agent] = ga.population[0].copy()
            else:
                actor = initial_actor(self.type, agent_rng(cfg.seed, _ACTOR, k))
                state.learners[agent] = {"actor": actor.to_dict(), "critic": critic.to_dict(),
                                         "learning_rate": FRL_LEARNING_RATE}
                state.champion[agent] = actor.genome()
        if cfg.protocol != "robust":
            state.curve = None
        return state

    def _exports(self, state: RunState) -> dict:
        out = {}
        for agent in AGENTS:
            if self.type.learning == "ga":
                actor = actor_from_genome(self.actor_kind, state.champion[agent])
                critic = critic_from_dict(state.critics[agent])
            else:
                actor = actor_from_genome(self.actor_kind,
                                          state.learners[agent]["actor"]["genome"])
                critic = critic_from_dict(state.learners[agent]["critic"])
            out[agent] = {"actor": actor.export(), "critic": critic.export()}
        return out

    # ------------------------------------------------------------------ running
    def run(self, resume: bool = False, overwrite: bool = False,
            folder: RunFolder | None = None, saved: dict | None = None) -> dict:
        """Train until success, ``max_generations`` or ``max_sim_seconds``; return the summary.

        ``folder`` and ``saved`` come from a :meth:`RunFolder.open` done by the caller (the
        CLI opens the folder before Ray starts); without them the folder is opened here.
        RunFolderError (a ValueError) when the folder cannot be used as asked.
        """
        if folder is None:
            folder = RunFolder(self.out)
            saved = folder.open(self.config.result_affecting(), resume, overwrite)
        try:
            return self._run(folder, saved)
        finally:
            if self._learning_ahead is not None:  # the run ended before a generation took it
                self._learning_ahead.cancel()
                self._learning_ahead = None
            folder.close()

    def _run(self, folder: RunFolder, saved: dict | None) -> dict:
        cfg = self.config
        if saved is not None:
            state = RunState(**{"curve": None, **saved})
            self._restore_initial_exports()
        else:
            state = self._initial_state()
            self._snapshot(state)
            artifacts.write_config(self.out, cfg.to_dict(), self.pool.worker_platforms(),
                                   cfg.command())
            artifacts.write_exports(self.out / "export_initial.npz", self._exports(state))
        split = {"generations_s": 0.0, "checkpoint_io_s": 0.0, "held_out_s": 0.0}
        while (state.generation < cfg.max_generations
               and state.sim_seconds < cfg.max_sim_seconds
               and not (cfg.options.stop_on_success and state.first_success is not None)):
            t0 = time.perf_counter()
            if self.type.learning == "ga":
                timing = self._ga_iteration(state)
            else:
                timing = self._frl_iteration(state)
            timing["total_s"] = time.perf_counter() - t0
            split["generations_s"] += timing["total_s"]
            state.timings.append({"generation": state.generation, **timing})
            state.generation += 1
            self._snapshot(state)
            t0 = time.perf_counter()
            folder.save_checkpoint(cfg.result_affecting(), vars(state))
            self._write_tables(state)
            for logger in self.loggers:
                logger.generation(state, cfg)
            split["checkpoint_io_s"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        summary = self._finish(state)
        split["held_out_s"] = time.perf_counter() - t0
        self.wall_split = split
        atomic_write(self.out / HELD_OUT_TIMING, json.dumps(  # wall time: not a result
            {"held_out_wall_s": split["held_out_s"]}))
        return summary

    def _restore_initial_exports(self) -> None:
        """A resumed run whose export_initial.npz is gone writes it again: the start state
        derives from the run seed alone, so the file is the one the run first wrote."""
        path = self.out / "export_initial.npz"
        if not path.exists():
            artifacts.write_exports(path, self._exports(self._initial_state()))
            print(f"{path} was missing; written again from the run seed", file=sys.stderr)

    def _snapshot(self, state: RunState) -> None:
        """Add the learning curve's points that the run has reached (``workers.training.curve``)."""
        if state.curve is not None:
            state.curve = curve.snapshot_due(state.curve, state.sim_seconds, state.generation,
                                             self._returned(state.champion),
                                             self.config.max_sim_seconds,
                                             self.curve_points_s)

    def _ga_iteration(self, state: RunState) -> dict:
        cfg = self.config
        gas = {a: search_from_dict(self.type, cfg.ga_config(), state.ga[a]) for a in AGENTS}
        pops = {a: gas[a].ask() for a in AGENTS}
        critics = {a: critic_from_dict(state.critics[a]) for a in AGENTS}
        ctx = GenerationContext(config=cfg, generation=state.generation,
                                actor_kind=self.actor_kind, map=self._map,
                                incumbent={a: np.asarray(state.champion[a]) for a in AGENTS},
                                memory=state.memory, learn=self._learn,
                                stream=self.pool.stream, workers=self.pool.size,
                                beside=getattr(self.pool, "beside", None),
                                ahead=self._ahead, learning_ahead=self._learning_ahead,
                                learner=getattr(self.pool, "learner", None),
                                next_population=(self._next_population(gas)
                                                 if state.generation + 1 < cfg.max_generations
                                                 else None))
        offered = len(self._ahead)
        outcome = self.protocol.generation(ctx, pops, critics)
        self._used_ahead = offered - len(self._ahead)  # taken (popped) by the map or the race
        t0 = time.perf_counter()
        for a in AGENTS:
            gas[a].tell(outcome.fitness[a])
            state.ga[a] = gas[a].to_dict()
            state.critics[a] = critics[a].to_dict()
        ga_s = time.perf_counter() - t0
        state.champion = outcome.champion
        state.sim_seconds += outcome.steps / self.control_hz
        state.episodes += outcome.episodes
        self._log_row(state, outcome.row, outcome.trace)
        self._ahead, self._learning_ahead = outcome.ahead, outcome.learning_ahead
        return {**outcome.timings, "ga_s": ga_s, "tasks_ahead": self._used_ahead}

    def _next_population(self, gas: dict):
        """``next_population(fitness)`` for work ahead: copies of this generation's searches
        told ``fitness`` and asked, as the next generation's own will be."""
        cfg = self.config

        def ask_next(fitness: dict) -> dict:
            out = {}
            for a in AGENTS:
                search = search_from_dict(self.type, cfg.ga_config(), gas[a].to_dict())
                search.tell(fitness[a])
                out[a] = search.ask()
            return out
        return ask_next

    def _map(self, tasks: list, on_result=None) -> list:
        """The pool's results of ``tasks`` in order; those the last generation computed
        ahead (``GenerationOutcome.ahead``, matched by ``task_key``) are not run again.
        ``on_result(index, result)``, if given, is told each result as it comes in: those
        from ahead first, then the pool's as they finish."""
        ahead = self._ahead  # the generation's ctx.ahead: what is taken here is popped
        keys = [task_key(t) for t in tasks] if ahead else [None] * len(tasks)
        taken = {n: ahead.pop(k) for n, k in enumerate(keys) if k in ahead}
        todo = [n for n in range(len(tasks)) if n not in taken]
        for n, result in taken.items() if on_result is not None else ():
            on_result(n, result)
        told = None if on_result is None else (lambda i, result: on_result(todo[i], result))
        ran = iter(self.pool.map([tasks[n] for n in todo], on_result=told) if todo else [])
        results = [taken[n] if n in taken else next(ran) for n in range(len(tasks))]
        if [r.index for r in results] != [t[1]["index"] for t in tasks]:
            raise RuntimeError("pool returned results out of order")
        return results

    def _frl_iteration(self, state: RunState) -> dict:
        cfg, k = self.config, state.generation
        sam_seeds = {a: derived_seed(cfg.seed, _SAM, i, k) for i, a in enumerate(AGENTS)}
        t0 = time.perf_counter()
        trial, learners = self.pool.map([("frl_trial", {
            "actor_kind": self.actor_kind, "learners": state.learners,
            "seed": derived_seed(cfg.seed, _CHAMPION, k), "max_time_s": cfg.max_walk_time_s,
            "sam_seeds": sam_seeds, "record": True})])[0]
        state.learners = learners
        state.champion = {a: learners[a]["actor"]["genome"] for a in AGENTS}
        state.critics = {a: learners[a]["critic"] for a in AGENTS}
        state.sim_seconds += trial.steps / self.control_hz
        state.episodes += 1
        fitness = {a: 1.0 / (trial.agents[a].mean_abs_r_hat + 1e-3) for a in AGENTS}
        self._log_row(state, {
            "best_fitness_x": fitness["agent_x"], "best_fitness_y": fitness["agent_y"],
            "mean_fitness_x": fitness["agent_x"], "mean_fitness_y": fitness["agent_y"],
            "champion_walk_time_s": trial.walk_time_s, "champion_distance_m": trial.distance_m,
            "champion_planned_distance_m": trial.planned_distance_m,
            "champion_fell": trial.fell, "champion_successes": int(trial.success),
            "success": bool(trial.success)}, trial.trace)
        return {"rollout_s": time.perf_counter() - t0, "rollout_compute_s": trial.compute_s,
                "critic_update_s": 0.0, "champion_s": 0.0, "champion_compute_s": 0.0,
                "ga_s": 0.0}

    @staticmethod
    def _learn(critic, transitions: dict) -> None:
        x, r, x_next, failed = (transitions["x"], transitions["r"], transitions["x_next"],
                                transitions["failed"])
        for k in range(len(r)):
            critic.update(x[k], float(r[k]), x_next[k], start=False, failed=bool(failed[k]))

    def _log_row(self, state: RunState, fields: dict, trace: dict | None) -> None:
        iteration = state.generation + 1
        state.rows.append({"generation": iteration, **fields,
                           "sim_seconds_total": state.sim_seconds,
                           "episodes_total": state.episodes})
        if trace:
            artifacts.write_trace(self.out / "zmp_last.csv", trace, self.config.trace_digits)
        if fields["success"] and state.first_success is None:
            state.first_success = iteration
            state.sim_seconds_to_success = state.sim_seconds
            if trace:
                artifacts.write_trace(self.out / "zmp_first_success.csv", trace,
                                      self.config.trace_digits)

    def _write_tables(self, state: RunState) -> None:
        extra = [c for c in getattr(self.protocol, "optional_columns", ())
                 if any(c in row for row in state.rows)]
        artifacts.write_table(self.out / "generations.csv", state.rows,
                              artifacts.GENERATION_COLUMNS + self.protocol.columns + extra)
        artifacts.write_table(self.out / "timings.csv", state.timings)

    def _returned(self, champion: dict) -> dict:
        """The genomes the run returns for a champion pair: the champion's, or under
        ``champion_shrink`` f < 1 the actors (1 − f)·start + f·champion
        (``agent_types.shrunk_toward_start``)."""
        f = getattr(self.config.options, "champion_shrink", 1.0)
        if f == 1:
            return {a: np.asarray(champion[a]) for a in AGENTS}
        start = start_genome(self.config.agent_spec.actor, self.config.start)
        return {a: shrunk_toward_start(self.actor_kind, champion[a], start, f)
                for a in AGENTS}

    def _finish(self, state: RunState) -> dict:
        cfg = self.config
        for logger in self.loggers:
            logger.finish()
        first, last = self.out / "zmp_first_success.csv", self.out / "zmp_last.csv"
        if first.exists() and last.exists() and first.read_bytes() == last.read_bytes():
            first.unlink()  # the first success was the last walk: keep no byte copy
        artifacts.write_exports(self.out / "export_final.npz", self._exports(state))
        policy = {"agent": cfg.agent_type, "actor_kind": self.actor_kind,
                  "agents": {a: {"genome": g}
                             for a, g in self._returned(state.champion).items()},
                  "critics": state.critics, "env": cfg.env_config_dict()}
        artifacts.write_policy(self.out / "policy.json", policy)
        held_out = evaluate_policy(self.pool, policy, cfg.seed, cfg.held_out_seeds,
                                   cfg.max_walk_time_s)
        artifacts.write_table(self.out / "held_out.csv",
                              [{k: v for k, v in r.items() if k != "trace"} for r in held_out])
        controllers = [summarise("champion", held_out, policy)]
        cache = Path(cfg.reference_cache) if cfg.reference_cache else self.out
        known = {curve.genome_key(self.actor_kind, self._returned(state.champion)): held_out}
        for name in REFERENCES:
            rows = reference_rows(self.pool, name, cfg.env_config_dict(), cfg.seed,
                                  cfg.held_out_seeds, cfg.max_walk_time_s, cache)
            reference = _reference(name, cfg)
            controllers.append(summarise(name, rows, reference))
            if reference["actor_kind"] == self.actor_kind:
                known[curve.genome_key(self.actor_kind, {
                    a: reference["agents"][a]["genome"] for a in AGENTS})] = rows
        artifacts.write_table(self.out / "held_out_summary.csv", controllers)
        if state.curve is not None:
            self._write_curve(state, policy, held_out, known)
        champion = controllers[0]
        summary = {"agent": cfg.agent_type, "protocol": cfg.protocol, "seed": cfg.seed,
                   "iterations": state.generation,
                   "iterations_to_success": state.first_success,
                   "sim_seconds_to_success": state.sim_seconds_to_success,
                   "held_out_successes": champion["successes"],
                   "held_out_seeds": champion["seeds"],
                   "held_out_success_rate": champion["successes"] / champion["seeds"],
                   "held_out_wilson_95": [champion["wilson_low"], champion["wilson_high"]],
                   "sim_seconds_total": state.sim_seconds, "episodes_total": state.episodes,
                   "held_out": controllers}
        atomic_write(self.out / "summary.json", json.dumps(summary, indent=2))
        return summary


    def _write_curve(self, state: RunState, policy: dict, held_out: list[dict],
                     known: dict) -> None:
        """curve.csv: every snapshot on the curve's held-out seeds (read off ``known``
        walks where it is one of them), then the end."""
        cfg = self.config
        count = curve.curve_seed_count(cfg.held_out_seeds)

        def walk(genomes: dict) -> list[dict]:
            snap = {**policy, "agents": {a: {"genome": g} for a, g in genomes.items()}}
            return evaluate_policy(self.pool, snap, cfg.seed, count, cfg.max_walk_time_s)

        final = {"point_s": cfg.max_sim_seconds, "generation": state.generation,
                 "sim_seconds": state.sim_seconds, "rows": held_out}
        rows = curve.curve_rows(state.curve, self.actor_kind, walk, known, final, count)
        artifacts.write_table(self.out / curve.CURVE_FILE, rows, curve.CURVE_COLUMNS)


def _reference(name: str, cfg: TrainConfig) -> dict:
    from biped_marl.workers.evaluation.held_out import reference_policy

    return reference_policy(name, cfg.env_config_dict())
