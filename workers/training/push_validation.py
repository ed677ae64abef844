"""Push validation: how a champion candidate takes pushes near the ankle-strategy bound.

The validation walks of ``workers.training.validation`` meet the task's own pushes (0.5–1.5 N·s), a
third of the impulses at which survival drops, so nothing there sees how much push a law
can take, or in which direction it gives way. A law with an offset in its action at zero
error trades push tolerance between forward and backward about 1 N·s per degree
(``docs/experiments/balance-quality.md``); the ``sturdy`` champion rule asks every
candidate to take pushes in all four directions too.

Each candidate walks ``PUSH_VALIDATION_SEEDS`` × ``PUSH_PHASES`` scenarios in each of the
four directions, one push per walk, of ``PUSH_BOUND_SHARE`` of the capture-point bound
m·ω·d of the push's plane (``workers.evaluation.pushes``), at ``PUSH_AT_S`` plus a fraction of the
gait cycle, watched for ``PUSH_WATCH_S`` after it; the task's other disturbances come from
the scenario seed. Its *push score* is, summed over the two planes, the pushes survived in
the plane's weaker direction: an offset that buys one direction with the other lowers it.
"""

from __future__ import annotations

from biped_marl.tasks import PRESETS

from biped_marl.workers.training.generation import GenerationContext, rollout_task
from biped_marl.workers.evaluation.pushes import DIRECTIONS_DEG, PLANE_OF, capture_point_bound, gait_facts, single_push_ranges
from biped_marl.workers.evaluation.seeds import push_validation_seeds

PUSH_VALIDATION_SEEDS = 3
"""Scenario seeds of the push validation, fixed for the run (``seeds.push_validation_seeds``)."""
PUSH_PHASES = 4
"""Push times per gait cycle, evenly spaced."""
PUSH_BOUND_SHARE = 0.9
"""Push impulse as a share of the capture-point bound of its plane (4.63 N·s sagittal, 2.57
N·s frontal for the default robot at the gait plan's CoM height of 0.534 m: pushes of 4.17
and 2.32 N·s, about where the linear law (3, 1) survives half of the pushes in its weaker
direction of each plane: J50 forward 4.00, right 2.00 N·s)."""
PUSH_AT_S = 4.0
"""Time of the phase-0 push (s): the walk has settled into its gait."""
PUSH_WATCH_S = 4.0
"""Time watched after the push (s): a fall it causes comes within about 2 s."""
PUSH_SLACK = 1
"""Push scores within this many pushes of the best count as alike (``sturdy`` rule)."""
DIRECTION_ORDER = tuple(DIRECTIONS_DEG)
"""Directions by index, as a push record keeps them."""


def push_impulses_ns() -> dict:
    """The push validation's impulse per plane (N·s)."""
    bound = capture_point_bound(gait_facts()[1])
    return {plane: PUSH_BOUND_SHARE * value for plane, value in bound.items()}


def longest_push_walk_s() -> float:
    """The length of the push validation's longest walk (s): the env must plan that far."""
    cycle_s = gait_facts()[0]
    return PUSH_AT_S + cycle_s * (PUSH_PHASES - 1) / PUSH_PHASES + PUSH_WATCH_S


def push_walks(run_seed: int, disturbances: str) -> list[tuple[int, int, dict, float]]:
    """Every push walk of the validation, in a fixed order: (direction index, scenario
    seed, disturbance ranges, walk length in s)."""
    if disturbances not in PRESETS:
        raise ValueError(f"disturbances must be one of {sorted(PRESETS)}, got "
                         f"{disturbances!r}")
    cycle_s = gait_facts()[0]
    impulse = push_impulses_ns()
    walks = []
    for seed in push_validation_seeds(run_seed, PUSH_VALIDATION_SEEDS):
        for phase in range(PUSH_PHASES):
            at_s = PUSH_AT_S + cycle_s * phase / PUSH_PHASES
            for d, name in enumerate(DIRECTION_ORDER):
                ranges = single_push_ranges(disturbances, impulse[PLANE_OF[name]],
                                            DIRECTIONS_DEG[name], at_s)
                walks.append((d, seed, ranges, at_s + PUSH_WATCH_S))
    return walks


def push_tasks(ctx: GenerationContext, genomes: dict, critics: dict, first_index: int
               ) -> tuple[list[int], list]:
    """The pool tasks of one candidate's push validation and the direction of each."""
    directions, tasks = [], []
    for d, seed, ranges, length_s in push_walks(ctx.config.seed, ctx.config.disturbances):
        directions.append(d)
        tasks.append(rollout_task(ctx, genomes, critics, seed, length_s,
                                  first_index + len(tasks), disturbances=ranges,
                                  keep_transitions=False))
    return directions, tasks


def push_record(directions: list[int], results: list) -> list[list]:
    """The cache's form of a push validation: [direction index, survived] per walk."""
    return [[int(d), bool(not r.fell)] for d, r in zip(directions, results)]


def push_score(record: list) -> int:
    """Summed over the planes, the pushes survived in the plane's weaker direction."""
    planes: dict = {}
    for name, count in direction_survivals(record).items():
        planes.setdefault(PLANE_OF[name], []).append(count)
    return sum(min(counts) for counts in planes.values())


def direction_survivals(record: list) -> dict:
    """Pushes survived per direction name."""
    out = {name: 0 for name in DIRECTION_ORDER}
    for d, ok in record:
        out[DIRECTION_ORDER[int(d)]] += bool(ok)
    return out
