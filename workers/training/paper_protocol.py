"""The paper's protocol (recipe ``paper``): §5.3's loop as first built, kept bit for bit.

Pair i of the two populations walks one window from its own reset seed; fitness is the
critic's 1/|r̂| with fallers capped below survivors; the champion is the argmax pair, walked
once for 120 s, and the critics learn from that walk too; one 120 s walk is a success. A
golden run in ``tests/golden/`` guards its bytes.
"""

from __future__ import annotations

import time

import numpy as np

from dataclasses import dataclass

from biped_marl import fixed_order
from biped_marl.agents.paper import (CROSSOVER_PROBABILITY, MUTATION_PROBABILITY,
                                     MUTATION_RANGE, POPULATION)

from biped_marl.env import AGENTS
from biped_marl.workers.training.generation import GenerationContext, GenerationOutcome, rollout_task
from biped_marl.workers.evaluation.seeds import CHAMPION, RESET, derived_seed


FRL_LEARNING_RATE = 0.01
"""η of the FRL actor update (the FRL baselines learn online under this protocol)."""


@dataclass(frozen=True)
class PaperOptions:
    """What the paper protocol computes with (§5.1; one line per option)."""

    population: int = POPULATION
    """GA population per agent (§5.1: 100)."""
    window_s: float = 6.0
    """GA evaluation window W (s): five gait cycles of 1.2 s."""
    crossover_probability: float = CROSSOVER_PROBABILITY
    """GA crossover probability (§5.1: 0.9)."""
    mutation_probability: float = MUTATION_PROBABILITY
    """Probability that a child is mutated at one site (§5.1: 0.1)."""
    mutation_range: float = MUTATION_RANGE
    """A mutation adds U(−range, range) gene scales (§5.1: 1)."""
    init_noise: float = 0.1
    """Spread of the start population around the expert, in gene scales."""
    stop_on_success: bool = True
    """Stop at the first successful iteration, as the paper's protocol does."""

    def __post_init__(self) -> None:
        from biped_marl.workers.training.robust_options import check_number

        check_number("PaperOptions", "population", self.population, 1, integer=True)
        check_number("PaperOptions", "window_s", self.window_s, 0, above=True)
        if not isinstance(self.stop_on_success, bool):
            raise ValueError(f"PaperOptions.stop_on_success must be true or false, got "
                             f"{self.stop_on_success!r}")

    def window_disturbances(self, task: dict) -> None:
        """The windows meet the task's own pushes."""
        return None


class PaperProtocol:
    """The paper's protocol as first built, kept bit for bit (a golden run guards it)."""

    name = "paper"
    columns: list[str] = []

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        cfg, options, g = ctx.config, ctx.config.options, ctx.generation
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        tasks = [rollout_task(ctx, {a: pops[a][i] for a in AGENTS}, frozen,
                               derived_seed(cfg.seed, RESET, g, i), options.window_s, i)
                 for i in range(options.population)]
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
        seeds = [derived_seed(cfg.seed, CHAMPION, g)]
        t0 = time.perf_counter()
        trials = ctx.map([
            rollout_task(ctx, champion, {a: critics[a].to_dict() for a in AGENTS}, seed,
                          cfg.max_walk_time_s, k, record=k == 0)
            for k, seed in enumerate(seeds)])
        champion_s = time.perf_counter() - t0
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
