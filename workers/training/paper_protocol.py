"""The paper's protocol (``--protocol paper``): §5.3's loop as first built, kept bit for bit.

Pair i of the two populations walks one window from its own reset seed; fitness is the
critic's 1/|r̂| with fallers capped below survivors; the champion is the argmax pair, walked
once (or ``success_trials`` times) for 120 s; one 120 s walk is a success. A golden run in
``tests/golden/`` guards its bytes.
"""

from __future__ import annotations

import time

import numpy as np

from biped_marl import fixed_order

from biped_marl.env import AGENTS
from biped_marl.workers.training.generation import GenerationContext, GenerationOutcome, rollout_task
from biped_marl.workers.evaluation.seeds import CHAMPION, RESET, derived_seed


class PaperProtocol:
    """The paper's protocol as first built, kept bit for bit (a golden run guards it)."""

    name = "paper"
    columns: list[str] = []

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        cfg, g = ctx.config, ctx.generation
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        tasks = [rollout_task(ctx, {a: pops[a][i] for a in AGENTS}, frozen,
                               derived_seed(cfg.seed, RESET, g, i), cfg.window_s, i)
                 for i in range(cfg.population)]
        t0 = time.perf_counter()
        results = ctx.map(tasks)
        rollout_s = time.perf_counter() - t0
        fitness = {a: np.array([r.agents[a].fitness for r in results]) for a in AGENTS}
        t0 = time.perf_counter()
        for r in results:  # index order
            for a in AGENTS:
                ctx.learn(critics[a], r.agents[a].transitions)
        critic_s = time.perf_counter() - t0
        champion = {a: pops[a][int(np.argmax(fitness[a]))].copy() for a in AGENTS}
        seeds = [derived_seed(cfg.seed, CHAMPION, g)] + [
            derived_seed(cfg.seed, CHAMPION, g, k) for k in range(1, cfg.success_trials)]
        t0 = time.perf_counter()
        trials = ctx.map([
            rollout_task(ctx, champion, {a: critics[a].to_dict() for a in AGENTS}, seed,
                          cfg.max_walk_time_s, k, record=k == 0)
            for k, seed in enumerate(seeds)])
        champion_s = time.perf_counter() - t0
        if cfg.critics_learn_from_champion:
            for trial in trials:
                for a in AGENTS:
                    ctx.learn(critics[a], trial.agents[a].transitions)
        successes = sum(t.success for t in trials)
        trial = trials[0]
        row = {"best_fitness_x": float(fitness["agent_x"].max()),
               "best_fitness_y": float(fitness["agent_y"].max()),
               "mean_fitness_x": fixed_order.mean(fitness["agent_x"]),
               "mean_fitness_y": fixed_order.mean(fitness["agent_y"]),
               "champion_walk_time_s": trial.walk_time_s,
               "champion_distance_m": trial.distance_m,
               "champion_planned_distance_m": trial.planned_distance_m,
               "champion_fell": trial.fell, "champion_successes": successes,
               "success": successes == len(trials)}
        return GenerationOutcome(
            fitness=fitness, champion=champion, row=row, success=row["success"],
            steps=sum(r.steps for r in results + trials), episodes=len(results) + len(trials),
            trace=trial.trace,
            timings={"rollout_s": rollout_s,
                     "rollout_compute_s": sum(r.compute_s for r in results),
                     "critic_update_s": critic_s, "champion_s": champion_s,
                     "champion_compute_s": sum(t.compute_s for t in trials)})
