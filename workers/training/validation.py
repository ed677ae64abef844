"""The robust protocol's champion: validation walks, their records, the race and the choice.

Each candidate pair walks the run's M fixed validation seeds (``validation_seeds``); the walks
are cached per pair (:func:`pair_key`) as plain lists (:class:`ValidationWalk`), raced two
seeds at a time (:func:`race`), and the champion is chosen from the records
(:func:`select_champion`).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from biped_marl import fixed_order

from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.tasks import task_key
from biped_marl.workers.training.generation import GenerationContext, rollout_task
from biped_marl.workers.pool.task_streams import IN_FLIGHT, SequentialStream
from biped_marl.workers.evaluation.quality import SMOOTH_CHATTER_SHARE

RACE_SEEDS = 2
"""Validation seeds walked per racing round (see :func:`race`)."""


def pair_key(genomes: dict) -> str:
    """A stable key of a genome pair (its float64 bytes), for the validation cache."""
    h = hashlib.sha256()
    for a in AGENTS:
        h.update(np.asarray(genomes[a], dtype=np.float64).tobytes())
    return h.hexdigest()[:32]



@dataclass(frozen=True)
class ValidationWalk:
    """One validation walk of a candidate, as the validation cache keeps it (a plain list in
    the checkpoint: walk time, success, distance, planned distance, then the quality figures,
    which records written before they were measured lack)."""

    walk_time_s: float
    success: bool
    distance_m: float = math.nan
    planned_distance_m: float = math.nan
    zmp_rms_x_m: float = math.nan
    zmp_rms_y_m: float = math.nan
    chatter_x_share: float = math.nan
    chatter_y_share: float = math.nan

    @classmethod
    def of(cls, walk) -> "ValidationWalk":
        """From a rollout result."""
        q = walk.quality
        return cls(walk.walk_time_s, bool(walk.success), walk.distance_m,
                   walk.planned_distance_m, q["zmp_rms_x_m"], q["zmp_rms_y_m"],
                   q["chatter_x_share"], q["chatter_y_share"])

    @classmethod
    def from_list(cls, values: list) -> "ValidationWalk":
        """From the cache's list form."""
        return cls(float(values[0]), bool(values[1]), *map(float, values[2:]))

    def to_list(self) -> list:
        """The cache's list form."""
        return [self.walk_time_s, self.success, self.distance_m, self.planned_distance_m,
                self.zmp_rms_x_m, self.zmp_rms_y_m, self.chatter_x_share, self.chatter_y_share]


QUALITY_RULES = ("smooth",)
"""Champion rules whose records keep the walks' quality figures and choose by tracking
within SMOOTH_SLACK_SEEDS of the best record (the robust protocol's)."""
def successes_of(record: list, rule: str = "validated") -> int:
    """Validation seeds a cached record (a list of walk lists) counts as successes: walked
    120 s (under every rule)."""
    del rule
    return sum(bool(w[1]) for w in record)


def tracking_error_m(walks: list[ValidationWalk]) -> float:
    """Mean over the walks of the sum of both planes' RMS ZMP errors (m); NaN-free records
    only (a record without quality figures counts as +inf: never preferred for it)."""
    values = [w.zmp_rms_x_m + w.zmp_rms_y_m for w in walks]
    if not values or any(math.isnan(v) for v in values):
        return math.inf
    return fixed_order.mean(values)


def plane_errors_m(walks: list[ValidationWalk]) -> tuple[float, float]:
    """Mean over the walks of each plane's RMS ZMP error (m): (sagittal, frontal); +inf for
    a record without quality figures."""
    if not walks:
        return math.inf, math.inf
    means = []
    for plane in ("x", "y"):
        values = [getattr(w, f"zmp_rms_{plane}_m") for w in walks]
        means.append(math.inf if any(math.isnan(v) for v in values)
                     else fixed_order.mean(values))
    return means[0], means[1]


SMOOTH_SLACK_SEEDS = 1
"""champion "smooth": candidates within this many validation seeds of the best record the run
has seen count as walking alike (1 of 16 lies well inside either's Wilson interval), and
among them the best tracking wins."""


def slack(rule: str) -> int:
    """Validation seeds by which a candidate may trail the best record and still be chosen."""
    return SMOOTH_SLACK_SEEDS if rule in QUALITY_RULES else 0


def success_floor(records: list[list], rule: str, best_ever: int = 0) -> int:
    """The fewest successes a candidate may have and still be chosen under ``rule``: the
    most of ``records`` (or ``best_ever``), less the rule's slack."""
    return max([best_ever] + [successes_of(r, rule) for r in records]) - slack(rule)


def choice_floor(records: list[list], rule: str, best_ever: int = 0,
                 start_floor: int = 0) -> int:
    """The fewest successes a candidate of ``records`` may have and still be chosen:
    ``success_floor``, raised to ``start_floor`` (the start pair's successes,
    ``champion_floor`` "start") as far as some candidate here reaches it."""
    most = max(successes_of(r, rule) for r in records)
    return max(success_floor(records, rule, best_ever), min(start_floor, most))


def select_champion(records: list[list], rule: str = "validated", best_ever: int = 0,
                    start_floor: int = 0) -> tuple[int, int, float]:
    """The best candidate on validation; ``records[c]`` holds one walk list per validation
    seed (``ValidationWalk``'s list form).

    - ``validated``: most seeds succeeded, then the longest total walk, then the earliest in
      the list (the incumbent comes first);
    - ``smooth`` (the robust protocol's): of the candidates within SMOOTH_SLACK_SEEDS of the
      most seeds succeeded (by any candidate here, or ``best_ever``, the best record of the
      run), the smallest mean RMS ZMP tracking error of its walks (both planes), then the
      most seeds, then the longest total walk, then the earliest.

    Under ``smooth``, ``start_floor`` (the start pair's successes, ``champion_floor``
    "start") raises the floor to at least that, as far as some candidate here reaches it.

    Returns (index, successes, total walk time in s)."""
    if not records:
        raise ValueError("select_champion needs at least one candidate")
    floor = choice_floor(records, rule, best_ever, start_floor)
    eligible = [n for n, r in enumerate(records)
                if rule not in QUALITY_RULES or successes_of(r, rule) >= floor]
    keys = []
    for n in eligible:
        walks = [ValidationWalk.from_list(w) for w in records[n]]
        walked = total_walk_s(records[n])
        if rule in QUALITY_RULES:
            keys.append((-tracking_error_m(walks), successes_of(records[n], rule), walked, -n))
        else:
            keys.append((successes_of(records[n], rule), walked, -n))
    best = max(keys)
    index = -best[-1]
    return index, successes_of(records[index], rule), best[-2]


def total_walk_s(record: list) -> float:
    """Seconds walked over a record's walks (s), summed in a fixed order."""
    return fixed_order.fsum([ValidationWalk.from_list(w).walk_time_s for w in record])


def best_record(cache: dict, rule: str = "validated") -> int:
    """The most validation seeds any candidate of the run counts as successes under ``rule``
    (0 for an empty cache)."""
    return max((successes_of(r, rule) for r in cache.values()), default=0)


def smooth_enough(record: list) -> bool:
    """Whether a record's walks chatter on at most SMOOTH_CHATTER_SHARE of their steps in
    each plane, on average."""
    walks = [ValidationWalk.from_list(w) for w in record]
    return all(fixed_order.mean([getattr(w, f"chatter_{p}_share") for w in walks])
               <= SMOOTH_CHATTER_SHARE for p in ("x", "y"))


def walk_record(walk, rule: str) -> list:
    """A validation walk as the cache keeps it: with its quality figures under the
    ``smooth`` champion rule, the first four fields alone otherwise (the bytes of runs
    written before quality was measured)."""
    record = ValidationWalk.of(walk).to_list()
    return record if rule in QUALITY_RULES else record[:4]


def lookahead(workers: int, candidates: int) -> int:
    """Rounds of the race queued at once: two, or as many as it takes for ``candidates``
    racing RACE_SEEDS walks per round to give each of ``workers`` actors IN_FLIGHT walks."""
    per_round = max(1, candidates) * RACE_SEEDS
    return max(2, math.ceil(IN_FLIGHT * workers / per_round))


def race(ctx: GenerationContext, fresh: list, seeds: list, critics: dict,
          known: list, best_ever: int = 0, background=None) -> tuple[list, dict]:
    """Walk the fresh candidates on the validation seeds, RACE_SEEDS at a time, and drop
    a candidate as soon as it cannot win: its successes plus the seeds left fall short of
    the successes some candidate already has (or ``best_ever``), less the rule's slack.
    Exact (a dropped candidate could never be champion, now or later, as the best record
    never gets worse).

    Later rounds' walks are queued while the current round finishes (``lookahead``
    rounds, enough to keep every worker busy), so no worker idles at a round's end;
    decisions use complete rounds only, so the records, the walks counted and their order
    are those of a round-by-round race whatever the pool, and a queued walk of a dropped
    candidate is discarded (wasted work, never counted). ``background`` (optional) offers
    work for idle actors: ``background.tasks(finished)`` is asked after every walk, with the
    background results so far, until it gives None; each (key, task) it gives goes on the
    stream's background queue, and ``background.collect(results)`` gets what finished of it
    (key -> result) at the end; the race never waits for it and decides nothing by it. A
    walk whose result the last generation computed ahead (``ctx.ahead``, by ``task_key``)
    is taken from there. Returns the walks and, per candidate key, (trace of its first
    walk, its record)."""
    rounds = [seeds[s:s + RACE_SEEDS] for s in range(0, len(seeds), RACE_SEEDS)]
    records = {k: [] for _, k in fresh}
    traces: dict = {}
    walks_all: list = []
    rule = "smooth" if ctx.config.protocol == "robust" else "validated"
    margin = slack(rule)
    floor = max([best_ever] + [successes_of(r, rule) for r in known])
    active = list(range(len(fresh)))
    done: dict = {}
    with (ctx.stream() if ctx.stream is not None else SequentialStream(ctx.map)) as stream:
        def queue_round(r: int) -> None:
            for c in active:
                for m, seed in enumerate(rounds[r]):
                    task = rollout_task(
                        ctx, fresh[c][0], critics, seed, ctx.config.max_walk_time_s,
                        len(done) + stream.pending, record=r == 0 and m == 0,
                        keep_transitions=False)
                    known = ctx.ahead.pop(task_key(task), None) if ctx.ahead else None
                    if known is not None:
                        done[(c, r, m)] = known
                    else:
                        stream.put((c, r, m), task)

        offered = background is None

        def offer() -> bool:
            tasks = background.tasks(stream.background_results)
            for key, task in tasks or ():
                stream.put_background(key, task)
            return tasks is None

        queued = 0
        while queued < min(lookahead(ctx.workers, len(active)), len(rounds)):
            queue_round(queued)
            queued += 1
        offered = offered or offer()
        for r, batch in enumerate(rounds):
            if not active:
                break
            need = [(c, r, m) for c in active for m in range(len(batch))]
            while any(key not in done for key in need):
                key, result = stream.next()
                done[key] = result
                offered = offered or offer()
            for c in active:
                mine = [done[(c, r, m)] for m in range(len(batch))]
                walks_all += mine
                k = fresh[c][1]
                if r == 0:
                    traces[k] = mine[0].trace
                records[k] += [walk_record(w, rule) for w in mine]
            left = len(seeds) - RACE_SEEDS * r - len(batch)
            floor = max([floor] + [successes_of(records[fresh[c][1]], rule) for c in active])
            active = [c for c in active
                      if successes_of(records[fresh[c][1]], rule) + left >= floor - margin]
            kept = set(active)
            stream.drop(lambda key: key[0] not in kept)
            while active and queued < min(r + 1 + lookahead(ctx.workers, len(active)),
                                          len(rounds)):
                queue_round(queued)
                queued += 1
    if background is not None:  # what was not offered or not run, its owner computes
        background.collect(stream.background_results)
    return walks_all, {k: (traces.get(k), records[k]) for _, k in fresh}
