"""Loggers: what a training run reports as it goes, apart from what it computes.

The Trainer calls each logger after every generation (``generation``) and once at the end
(``finish``); a logger reads the run's state and never changes it. ``ProgressLine`` is the
CLI's progress bar on stderr. Another logger (a CSV of the pool's health, a dashboard) is
one class with these two methods, passed as ``Trainer(..., loggers=[...])``.
"""

from __future__ import annotations

import sys
import time
from typing import Protocol


class Logger(Protocol):
    """The two hooks of a training logger."""

    def generation(self, state, config) -> None:
        """After a generation: ``state`` is the RunState (its last row is the generation's)."""

    def finish(self) -> None:
        """After the last generation, before the held-out walks."""


class ProgressLine:
    """One self-rewriting line on stderr: progress, best fitness, the champion's walk, how
    busy the pool was (``busy_share``), the pool's health (workers alive; a node that left,
    a worker restarted, on lines of their own) and an upper bound on the time left."""

    WIDTH = 20
    """Characters of the bar."""

    def __init__(self, pool, stream=None) -> None:
        self.pool = pool
        self.stream = stream if stream is not None else sys.stderr
        self.started = time.perf_counter()
        self.first_generation: int | None = None

    def generation(self, state, config) -> None:
        if self.first_generation is None:
            self.first_generation = state.generation - 1
        row = state.rows[-1]
        done = state.generation - self.first_generation
        wall = time.perf_counter() - self.started
        eta = wall / max(done, 1) * (config.max_generations - state.generation)
        budget_left = max(config.max_sim_seconds - state.sim_seconds, 0.0)
        spent = state.sim_seconds - (state.rows[-1 - done]["sim_seconds_total"]
                                     if len(state.rows) > done else 0.0)
        if spent > 0:  # whichever ends the run first: the generations or the budget
            eta = min(eta, budget_left * wall / spent)
        share = max(state.generation / config.max_generations,
                    state.sim_seconds / config.max_sim_seconds)
        filled = int(self.WIDTH * min(share, 1.0))
        health = self.pool.health() if hasattr(self.pool, "health") else ""
        busy = busy_share(state.timings[-1] if state.timings else {},
                          getattr(self.pool, "size", 1))
        health = (f"pool busy {busy:.0%}  " if busy is not None else "") + health
        events = getattr(self.pool, "events", [])
        for event in events:  # a node left, an actor restarted: say so on its own line
            print(f"\n{event}", file=self.stream, flush=True)
        events.clear()
        print(f"\r[{'#' * filled}{'.' * (self.WIDTH - filled)}] gen {state.generation}  "
              f"{state.sim_seconds:.0f}/{config.max_sim_seconds:.0f} sim-s  "
              f"best fit x {row['best_fitness_x']:.3g} y {row['best_fitness_y']:.3g}  "
              f"champion {row['champion_walk_time_s']:.1f} s  {health}  ETA ≤ {eta:.0f} s",
              end="", file=self.stream, flush=True)

    def finish(self) -> None:
        print(file=self.stream)


def busy_share(timing: dict, workers: int) -> float | None:
    """The share of a generation's wall time that the pool's ``workers`` spent computing:
    its rollouts' and validation walks' compute time over workers × the generation's time
    (None when the timing lacks them, as under the paper protocol's first builds)."""
    try:
        compute = timing["rollout_compute_s"] + timing["champion_compute_s"]
        total = timing["total_s"]
    except KeyError:
        return None
    return compute / (max(workers, 1) * total) if total > 0 else None
