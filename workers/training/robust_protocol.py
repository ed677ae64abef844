"""The robust protocol (``--protocol robust``, the default): the paper's two populations and
critics, made to generalise and to balance well.

A generation, in four steps:

1. **plan**: every genome walks the same K scenario seeds (common random numbers), with the
   task's pushes packed closer in time, beside the other agent's partner (cooperative
   coevolution, Potter & De Jong 1994: the best genome of the previous generation, or the
   validated champion);
2. **reduce**: one fitness per genome per agent (``workers.training.ranking``: windows survived, time
   survived, then the agent's critic), and the critics learn from their own agent's windows;
3. **candidates**: the incumbent, the generation's best pair (and with ``validation_top_k``
   the top genomes with their partners) walk the M fixed validation seeds
   (``workers.training.validation``), and the champion is chosen from their records;
4. **row**: the generations.csv fields; success means all M seeds (and, under the ``smooth``
   champion, smooth walks on them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from biped_marl import fixed_order

from biped_marl.env import AGENTS

from biped_marl.workers.evaluation.rollouts import FITNESS_EPSILON
from biped_marl.workers.training.generation import GenerationContext, GenerationOutcome, rollout_task
from biped_marl.workers.training.push_grade import grade_tasks, push_grade
from biped_marl.workers.training.push_validation import push_record, push_score, push_tasks
from biped_marl.workers.evaluation.quality import PLANES
from biped_marl.workers.training.ranking import KEY_FIELDS, RANKINGS, deciding_shares, ranking_key, ranks
from biped_marl.workers.evaluation.seeds import scenario_seeds, validation_seeds
from biped_marl.workers.training.confirmation import confirm, remember_start
from biped_marl.workers.training.validation import (QUALITY_RULES, ValidationWalk, best_record, choice_floor, pair_key,
                         race, select_champion, smooth_enough, successes_of, total_walk_s,
                         tracking_bar_m)

ROBUST_COLUMNS = [
    "mean_survived_x", "mean_survived_y", "best_survived_x", "best_survived_y",
    "validation_successes", "validation_seeds", "validation_walk_time_s",
    "champion_source", "candidates_walked", "validation_chatter_x_share",
    "validation_chatter_y_share", "validation_zmp_rms_x_m", "validation_zmp_rms_y_m"]
"""generations.csv columns the robust protocol adds after the pinned ones (the last four: the
champion's balance quality, the mean over its validation walks; ``workers.evaluation.quality``)."""
VALIDATION_FIGURES = ("chatter_x_share", "chatter_y_share", "zmp_rms_x_m", "zmp_rms_y_m")
"""The ``ValidationWalk`` figures logged, averaged, as ``validation_<figure>`` columns."""
PUSH_COLUMNS = ["validation_push_score"]
"""generations.csv columns of the ``sturdy`` champion rule alone: the champion's push score
(``workers.training.push_validation``)."""
GRADE_COLUMNS = ["mean_push_grade_x", "mean_push_grade_y", "best_push_grade_x",
                 "best_push_grade_y"]
"""generations.csv columns of the ``graded-pushes`` ranking alone: the push grade
(``workers.training.push_grade``) averaged over the population and of the top genome, per agent."""
DECIDED_COLUMNS = [f"decided_by_{field}_{plane}" for field in (*KEY_FIELDS, "tie")
                   for plane in PLANES]
"""generations.csv columns of the ranking's key fields (those of the run's ranking are
written): the share of the agent's genome pairs whose order that field decided, the first
field in which their keys differ (``ranking.deciding_shares``; "tie": equal keys)."""


def start_bar(ctx: GenerationContext, cache: dict) -> tuple | None:
    """The tracking bar of champion rule "sufficient" (``validation.tracking_bar_m`` of the
    start pair's validation record, which ``champion_floor`` "start" keeps); None under the
    other rules."""
    if ctx.config.champion != "sufficient":
        return None
    return tracking_bar_m(cache[ctx.memory["start_pair"]])


def start_floor(ctx: GenerationContext, cache: dict) -> int:
    """Validation seeds the start pair walked (``champion_floor`` "start"; 0 under "none").
    The start is the run's first incumbent, remembered by its key in the run's memory; a
    start the race dropped counts the seeds it walked before that (fewer than the winner's,
    so the floor does not bind)."""
    if ctx.config.champion_floor != "start":
        return 0
    remember_start(ctx)
    key = ctx.memory.setdefault("start_pair", pair_key(ctx.incumbent))
    return successes_of(cache[key], ctx.config.champion) if key in cache else 0


@dataclass
class Scores:
    """What the reduce step gives: per agent, by genome index."""

    fitness: dict
    """agent -> (P,) fitness for the GA (ranks of the ranking keys)."""
    critic_scores: dict
    """agent -> the critic's 1/(mean|r̂| + ε) per genome (logged as best/mean fitness)."""
    survived: dict
    """agent -> windows survived per genome."""
    order: dict
    """agent -> genome indices, best first (ties by index)."""
    push_grades: dict | None = None
    """agent -> push grade per genome (``graded-pushes`` ranking only)."""
    decided: dict | None = None
    """agent -> key field (or "tie") -> share of genome pairs it decided."""


@dataclass
class Validation:
    """What the candidates step gives."""

    source: str
    """Which candidate won: "incumbent", "x", "y" or "both"."""
    champion: dict
    """agent -> the champion's genome."""
    record: list
    """The champion's validation walks (list form)."""
    successes: int
    walked_s: float
    fresh: int
    """Candidates walked this generation (the others were cached)."""
    walks: list
    trace: dict | None
    push_score: int | None = None
    """The champion's push score (``sturdy`` champion rule only)."""


class RobustProtocol:
    """Common scenarios, survival first, coevolution, validated champion (module doc)."""

    name = "robust"
    columns = ROBUST_COLUMNS
    optional_columns = PUSH_COLUMNS + GRADE_COLUMNS + DECIDED_COLUMNS
    _race = staticmethod(race)

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        partner = self._partner(ctx)
        jobs = self._plan(ctx, pops, partner)
        window_ranges = ctx.config.window_disturbances_dict()
        tasks = [rollout_task(ctx, genomes, frozen, seed, ctx.config.window_s, n,
                              disturbances=window_ranges)
                 for n, (_, _, genomes, seed) in enumerate(jobs)]
        grade_jobs, grade_walks = self._grade_plan(ctx, pops, partner, frozen, len(tasks))
        t0 = time.perf_counter()
        results = ctx.map(tasks + grade_walks)
        rollout_s = time.perf_counter() - t0
        results, graded = results[:len(tasks)], results[len(tasks):]
        scores = self._reduce(ctx, jobs, results, pops[AGENTS[0]].shape[0],
                              self._grades(grade_jobs, graded))
        t0 = time.perf_counter()
        for (agent, _, _, _), r in zip(jobs, results):  # in task order
            for a in self._scored(ctx, agent):
                ctx.learn(critics[a], r.agents[a].transitions)
        critic_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        chosen = self._candidates(ctx, pops, partner, scores, frozen)
        validation_s = time.perf_counter() - t0
        row = self._row(ctx, scores, chosen)
        return GenerationOutcome(
            fitness=scores.fitness, champion=chosen.champion, row=row, success=row["success"],
            steps=sum(r.steps for r in results + graded) + sum(w.steps for w in chosen.walks),
            episodes=len(results) + len(graded) + len(chosen.walks), trace=chosen.trace,
            timings={"rollout_s": rollout_s,
                     "rollout_compute_s": sum(r.compute_s for r in results + graded),
                     "critic_update_s": critic_s, "champion_s": validation_s,
                     "champion_compute_s": sum(w.compute_s for w in chosen.walks)})

    # ------------------------------------------------------------------ 1. plan
    @staticmethod
    def _partner(ctx: GenerationContext) -> dict:
        """Whom each genome walks with: last generation's best pair, or the champion."""
        if ctx.config.partner == "best":
            return ctx.memory.get("partner", ctx.incumbent)
        return ctx.incumbent

    @staticmethod
    def _scored(ctx: GenerationContext, agent: str) -> tuple:
        """The agents a window scores: its own under coevolution, both under index pairing."""
        return AGENTS if ctx.config.pairing == "index" else (agent,)

    @staticmethod
    def _plan(ctx: GenerationContext, pops: dict, partner: dict) -> list[tuple]:
        """The window rollouts: (agent whose genome is scored, index, genomes, seed)."""
        cfg, g = ctx.config, ctx.generation
        jobs = []
        for agent_index, agent in enumerate(AGENTS):
            if cfg.pairing == "index" and agent_index > 0:
                break
            for i in range(pops[agent].shape[0]):
                if cfg.pairing == "coevolution":
                    genomes = {a: (pops[a][i] if a == agent else partner[a]) for a in AGENTS}
                    key = (agent_index, i)
                else:
                    genomes = {a: pops[a][i] for a in AGENTS}
                    key = (i,)
                seeds = (scenario_seeds(cfg.seed, g, cfg.scenarios) if cfg.common_seeds
                         else scenario_seeds(cfg.seed, g, cfg.scenarios, *key))
                jobs += [(agent, i, genomes, seed) for seed in seeds]
        return jobs

    @staticmethod
    def _grade_plan(ctx: GenerationContext, pops: dict, partner: dict, frozen: dict,
                    first_index: int) -> tuple[list, list]:
        """The push-grade walks of ``graded-pushes`` (``workers.training.push_grade``): (agent, index,
        directions, first task, task count) per genome, and the tasks; none otherwise."""
        if ctx.config.ranking != "graded-pushes":
            return [], []
        jobs, tasks = [], []
        for agent_index, agent in enumerate(AGENTS):
            for i in range(pops[agent].shape[0]):
                genomes = {a: (pops[a][i] if a == agent else partner[a]) for a in AGENTS}
                directions, mine = grade_tasks(ctx, PLANES[agent_index], genomes, frozen,
                                               first_index + len(tasks))
                jobs.append((agent, i, directions, len(tasks), len(mine)))
                tasks += mine
        return jobs, tasks

    @staticmethod
    def _grades(grade_jobs: list, results: list) -> dict | None:
        """agent -> push grade per genome index, or None without push-grade walks."""
        if not grade_jobs:
            return None
        grades: dict = {a: {} for a in AGENTS}
        for agent, i, directions, start, count in grade_jobs:
            grades[agent][i] = push_grade(directions, results[start:start + count])
        return {a: [grades[a][i] for i in sorted(grades[a])] for a in AGENTS}

    # ------------------------------------------------------------------ 2. reduce
    def _reduce(self, ctx: GenerationContext, jobs: list, results: list,
                population: int, push_grades: dict | None = None) -> Scores:
        """One fitness per genome per agent, from its K windows (and, under
        ``graded-pushes``, its push grade)."""
        windows = {a: [[] for _ in range(population)] for a in AGENTS}
        for (agent, i, _, _), r in zip(jobs, results):
            for a in self._scored(ctx, agent):
                windows[a][i].append(r)
        keys, critic_scores, survived = {}, {}, {}
        for a in AGENTS:
            keys[a], critic_scores[a], survived[a] = [], [], []
            for i, w in enumerate(windows[a]):
                mean_abs = fixed_order.mean([r.agents[a].mean_abs_r_hat for r in w])
                score = 1.0 / (mean_abs + FITNESS_EPSILON)
                grade = None if push_grades is None else push_grades[a][i]
                keys[a].append(ranking_key(ctx.config, ctx.generation, a, w, score, grade))
                critic_scores[a].append(score)
                survived[a].append(sum(not r.fell for r in w))
        fitness = {a: ranks(keys[a]) for a in AGENTS}
        order = {a: sorted(range(population), key=lambda i, a=a: (-fitness[a][i], i))
                 for a in AGENTS}
        decided = {a: deciding_shares(keys[a], RANKINGS[ctx.config.ranking]) for a in AGENTS}
        return Scores(fitness, critic_scores, survived, order, push_grades, decided)

    # ------------------------------------------------------------------ 3. candidates
    def _candidates(self, ctx: GenerationContext, pops: dict, partner: dict,
                    scores: Scores, frozen: dict) -> Validation:
        """Validate the candidates (cached walks are not walked again) and choose."""
        cfg = ctx.config
        best = {a: pops[a][scores.order[a][0]] for a in AGENTS}
        candidates: list[tuple[str, dict]] = []
        if cfg.champion == "argmax":
            candidates.append(("both", dict(best)))
        else:
            candidates.append(("incumbent", dict(ctx.incumbent)))
            x, y = AGENTS
            for i in scores.order[x][:cfg.validation_top_k]:
                candidates.append(("x", {x: pops[x][i], y: partner[y]}))
            for i in scores.order[y][:cfg.validation_top_k]:
                candidates.append(("y", {x: partner[x], y: pops[y][i]}))
            candidates.append(("both", dict(best)))
            if cfg.partner == "best":
                ctx.memory["partner"] = {a: np.array(best[a], dtype=float) for a in AGENTS}
        unique, seen = [], set()
        for source, genomes in candidates:
            k = pair_key(genomes)
            if k not in seen:
                seen.add(k)
                unique.append((source, genomes, k))
        cache = ctx.memory.setdefault("validation", {})
        seeds = validation_seeds(cfg.seed, cfg.validation_seeds)
        fresh = [(genomes, k) for _, genomes, k in unique if k not in cache]
        smooth = cfg.champion in QUALITY_RULES  # quality counts within a slack of the best
        walks, traces = self._race(ctx, fresh, seeds, frozen,
                                   [cache[k] for _, _, k in unique if k in cache],
                                   best_record(cache, cfg.champion) if smooth else 0)
        for _, k in fresh:
            cache[k] = traces[k][1]
        scores, best_push = None, 0
        if cfg.champion == "sturdy":
            scores, best_push, pushed = self._push_validate(ctx, unique, frozen)
            walks = walks + pushed
        best_ever = best_record(cache, cfg.champion) if smooth else 0
        index, successes, walked = select_champion([cache[k] for _, _, k in unique],
                                                   cfg.champion, best_ever, scores, best_push,
                                                   start_floor(ctx, cache),
                                                   start_bar(ctx, cache))
        if cfg.confirmation_seeds and index != 0:  # a challenger to the incumbent (first)
            confirmed, more = confirm(ctx, unique[index][1], unique[index][2], cache, frozen)
            walks = walks + more
            if not confirmed:
                index = 0
                successes = successes_of(cache[unique[0][2]], cfg.champion)
                walked = total_walk_s(cache[unique[0][2]])
        source, champion, key = unique[index]
        return Validation(source=source,
                          champion={a: np.array(champion[a], dtype=float) for a in AGENTS},
                          record=cache[key], successes=successes, walked_s=walked,
                          fresh=len(fresh), walks=walks,
                          trace=traces[key][0] if key in traces else None,
                          push_score=None if scores is None else scores[index])

    @staticmethod
    def _push_validate(ctx: GenerationContext, unique: list, frozen: dict
                       ) -> tuple[list, int, list]:
        """Push-walk the candidates that walk as well as the best (within the rule's slack, and
        not below the start under ``--champion-floor start``: ``choice_floor``, the floor
        the choice applies) and have no push record yet; return every candidate's push
        score (None when not push-walked), the best push score of the run, and the walks."""
        cfg, cache = ctx.config, ctx.memory["validation"]
        pushes = ctx.memory.setdefault("push_validation", {})
        floor = choice_floor([cache[k] for _, _, k in unique], cfg.champion,
                             best_record(cache, cfg.champion), start_floor(ctx, cache))
        todo = [(genomes, k) for _, genomes, k in unique
                if k not in pushes and successes_of(cache[k], cfg.champion) >= floor]
        jobs, tasks = [], []
        for genomes, k in todo:
            directions, mine = push_tasks(ctx, genomes, frozen, len(tasks))
            jobs.append((k, directions, len(tasks), len(mine)))
            tasks += mine
        results = ctx.map(tasks) if tasks else []
        for k, directions, start, count in jobs:
            pushes[k] = push_record(directions, results[start:start + count])
        scores = [push_score(pushes[k]) if k in pushes else None for _, _, k in unique]
        best = max((push_score(r) for r in pushes.values()), default=0)
        return scores, best, list(results)

    # ------------------------------------------------------------------ 4. row
    @staticmethod
    def _row(ctx: GenerationContext, scores: Scores, chosen: Validation) -> dict:
        """The generation's generations.csv fields."""
        cfg, record = ctx.config, chosen.record
        seeds = cfg.validation_seeds
        walks = [ValidationWalk.from_list(w) for w in record]
        success = chosen.successes == seeds and (cfg.champion not in ("smooth", "sturdy",
                                                                      "sufficient")
                                                 or smooth_enough(record))
        x, y = AGENTS
        return {"best_fitness_x": scores.critic_scores[x][scores.order[x][0]],
                "best_fitness_y": scores.critic_scores[y][scores.order[y][0]],
                "mean_fitness_x": fixed_order.mean(scores.critic_scores[x]),
                "mean_fitness_y": fixed_order.mean(scores.critic_scores[y]),
                "champion_walk_time_s": chosen.walked_s / len(record),
                "champion_distance_m": fixed_order.mean([w.distance_m for w in walks]),
                "champion_planned_distance_m": fixed_order.mean(
                    [w.planned_distance_m for w in walks]),
                "champion_fell": chosen.successes < seeds,
                "champion_successes": chosen.successes, "success": success,
                "mean_survived_x": fixed_order.mean(scores.survived[x]) / cfg.scenarios,
                "mean_survived_y": fixed_order.mean(scores.survived[y]) / cfg.scenarios,
                "best_survived_x": scores.survived[x][scores.order[x][0]] / cfg.scenarios,
                "best_survived_y": scores.survived[y][scores.order[y][0]] / cfg.scenarios,
                "validation_successes": chosen.successes, "validation_seeds": seeds,
                "validation_walk_time_s": chosen.walked_s, "champion_source": chosen.source,
                "candidates_walked": chosen.fresh,
                **{f"validation_{name}": fixed_order.mean([getattr(w, name) for w in walks])
                   for name in VALIDATION_FIGURES},
                **({} if chosen.push_score is None
                   else {"validation_push_score": chosen.push_score}),
                **({} if scores.push_grades is None else {
                    **{f"mean_push_grade_{p}": fixed_order.mean(scores.push_grades[a])
                       for a, p in zip(AGENTS, PLANES)},
                    **{f"best_push_grade_{p}": scores.push_grades[a][scores.order[a][0]]
                       for a, p in zip(AGENTS, PLANES)}}),
                **{f"decided_by_{field}_{p}": share for a, p in zip(AGENTS, PLANES)
                   for field, share in (scores.decided or {}).get(a, {}).items()}}
