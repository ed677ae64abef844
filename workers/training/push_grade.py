"""The push grade of the ``graded-pushes`` ranking: the search itself sees pushes near the bound.

The GA's windows push 0.5–1.5 N·s (the task's range), a third of the impulses at which
survival drops, so nothing the search ranks by sees how much push a law takes, or in which
direction it gives way (an offset in the action at zero error trades forward against
backward tolerance; ``docs/experiments/balance-quality.md``). Under ``graded-pushes`` every
genome also walks, beside its partner, single pushes in the two directions of its own plane
(agent_x forward and backward, agent_y left and right) of ``PUSH_BOUND_SHARE`` of the plane's
capture-point bound (``workers.training.push_validation``), at ``PUSH_GRADE_PHASES`` times of the gait
cycle half a cycle apart (so both feet are in support at one of them), from the generation's
own scenario seeds, shared by every genome of the generation (common random numbers). The
phases move by a quarter cycle from one generation to the next. A genome's *push grade* is
the pushes it survived in its plane's weaker direction: an offset that buys one direction
with the other lowers it.
"""

from __future__ import annotations

from biped_marl.workers.training.generation import GenerationContext, rollout_task
from biped_marl.workers.training.push_validation import PUSH_AT_S, PUSH_WATCH_S, push_impulses_ns
from biped_marl.workers.evaluation.pushes import DIRECTIONS_DEG, PLANE_OF, gait_facts, single_push_ranges
from biped_marl.workers.evaluation.seeds import push_grade_seeds

PUSH_GRADE_PHASES = 2
"""Push times per generation, half a gait cycle apart: 2 directions × 2 phases = 4 push walks
per genome (about 8.5 s each, some 70 % of its six 8 s windows)."""
PLANE_DIRECTIONS = {plane: tuple(name for name in DIRECTIONS_DEG if PLANE_OF[name] == plane)
                    for plane in ("x", "y")}
"""The two push directions of each plane."""


def push_times_s(generation: int) -> list[float]:
    """The generation's push times (s): PUSH_AT_S plus half-cycle steps, shifted by a quarter
    cycle in odd generations."""
    cycle_s = gait_facts()[0]
    shift = (generation % 2) / 4
    return [PUSH_AT_S + cycle_s * (shift + k / PUSH_GRADE_PHASES)
            for k in range(PUSH_GRADE_PHASES)]


def longest_grade_walk_s() -> float:
    """The length of the longest push-grade walk (s): the env must plan that far."""
    return max(push_times_s(0) + push_times_s(1)) + PUSH_WATCH_S


def grade_walks(run_seed: int, generation: int, plane: str, disturbances: str
                ) -> list[tuple[str, int, dict, float]]:
    """One genome's push walks in ``plane`` ("x" or "y") in a fixed order: (direction name,
    scenario seed, disturbance ranges, walk length in s)."""
    if plane not in PLANE_DIRECTIONS:
        raise ValueError(f"plane must be 'x' or 'y', got {plane!r}")
    impulse = push_impulses_ns()[plane]
    times = push_times_s(generation)
    seeds = push_grade_seeds(run_seed, generation, len(times))
    walks = []
    for seed, at_s in zip(seeds, times):
        for name in PLANE_DIRECTIONS[plane]:
            ranges = single_push_ranges(disturbances, impulse, DIRECTIONS_DEG[name], at_s)
            walks.append((name, seed, ranges, at_s + PUSH_WATCH_S))
    return walks


def grade_tasks(ctx: GenerationContext, plane: str, genomes: dict, critics: dict,
                first_index: int) -> tuple[list[str], list]:
    """The pool tasks of one genome's push walks in ``plane`` beside its partner
    (``genomes``: agent -> genome), and the direction of each; no transitions are kept (the
    critics learn from the windows alone)."""
    directions, tasks = [], []
    for name, seed, ranges, length_s in grade_walks(ctx.config.seed, ctx.generation, plane,
                                                    ctx.config.disturbances):
        directions.append(name)
        tasks.append(rollout_task(ctx, genomes, critics, seed, length_s,
                                  first_index + len(tasks), disturbances=ranges,
                                  keep_transitions=False))
    return directions, tasks


def push_grade(directions: list[str], results: list) -> int:
    """The pushes survived in the weaker of the walks' directions."""
    if len(directions) != len(results):
        raise ValueError(f"push_grade: {len(directions)} directions for {len(results)} walks")
    survived = {name: 0 for name in directions}
    for name, r in zip(directions, results):
        survived[name] += not r.fell
    return min(survived.values(), default=0)
