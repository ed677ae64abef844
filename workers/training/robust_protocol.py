"""The robust protocol (recipes ``robust`` and ``law-start``): the paper's two populations and
critics, made to generalise and to balance well. Its options: ``RobustOptions``.

A generation, in four steps:

1. **plan**: every genome walks the same K scenario seeds (common random numbers), with the
   task's pushes packed closer in time, beside the other agent's partner (cooperative
   coevolution, Potter & De Jong 1994: the best genome of the previous generation);
2. **reduce**: one fitness per genome per agent (``workers.training.ranking``: windows
   survived, then the chatter and tracking grades of the agent's plane, then time survived,
   then the agent's critic's value); the critics then learn from their own agent's windows
   on the driver, beside step 3 (which walks their frozen copies);
3. **candidates**: the incumbent and the generation's best pair walk the M fixed validation
   seeds (``workers.training.validation``), and the ``smooth`` champion rule chooses: of those
   within one seed of the most walked, the closest ZMP tracking;
4. **row**: the generations.csv fields; success means all M seeds, walked smoothly.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from biped_marl import fixed_order

from biped_marl.env import AGENTS

from biped_marl.agents.critics import critic_from_dict

from biped_marl.workers.evaluation.rollouts import FITNESS_EPSILON
from biped_marl.workers.evaluation.tasks import task_key
from biped_marl.workers.training.generation import GenerationContext, GenerationOutcome, rollout_task
from biped_marl.workers.training.learning_ahead import Adopted
from biped_marl.workers.evaluation.quality import PLANES
from biped_marl.workers.training.ranking import KEY_FIELDS, RANKINGS, deciding_shares, ranking_key, ranks
from biped_marl.workers.evaluation.seeds import scenario_seeds, validation_seeds
from biped_marl.workers.training.validation import (ValidationWalk, best_record, pair_key,
                                                   race, select_champion, smooth_enough,
                                                   successes_of)

RULE = "smooth"
"""The champion rule (``workers.training.validation.select_champion``)."""

ROBUST_COLUMNS = [
    "mean_survived_x", "mean_survived_y", "best_survived_x", "best_survived_y",
    "validation_successes", "validation_seeds", "validation_walk_time_s",
    "champion_source", "candidates_walked", "validation_chatter_x_share",
    "validation_chatter_y_share", "validation_zmp_rms_x_m", "validation_zmp_rms_y_m"]
"""generations.csv columns the robust protocol adds after the pinned ones (the last four: the
champion's balance quality, the mean over its validation walks; ``workers.evaluation.quality``)."""
VALIDATION_FIGURES = ("chatter_x_share", "chatter_y_share", "zmp_rms_x_m", "zmp_rms_y_m")
"""The ``ValidationWalk`` figures logged, averaged, as ``validation_<figure>`` columns."""
DECIDED_COLUMNS = [f"decided_by_{field}_{plane}" for field in (*KEY_FIELDS, "tie")
                   for plane in PLANES]
"""generations.csv columns of the ranking's key fields (those of the run's ranking are
written): the share of the agent's genome pairs whose order that field decided, the first
field in which their keys differ (``ranking.deciding_shares``; "tie": equal keys)."""


def start_floor(ctx: GenerationContext, cache: dict) -> int:
    """Validation seeds the start pair walked (``champion_floor`` "start"; 0 under "none").
    The start is the run's first incumbent, remembered by its key in the run's memory; a
    start the race dropped counts the seeds it walked before that (fewer than the winner's,
    so the floor does not bind)."""
    if ctx.config.options.champion_floor != "start":
        return 0
    key = ctx.memory.setdefault("start_pair", pair_key(ctx.incumbent))
    return successes_of(cache[key], RULE) if key in cache else 0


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


class _WorkAhead:
    """The next generation's work, offered to the race's idle actors: first its window
    rollouts, once the critics have learned (their partners are this generation's best
    genomes, known before the race; the race walks the frozen critics); then, once those
    windows are all in, the validation walks of the next generation's best pair (its ranking
    needs only those windows and the learned critics), when that pair is one the next race
    will walk. Nothing here changes a result: the next generation takes what finished,
    matched by ``task_key``, instead of running it again."""

    def __init__(self, protocol, ctx: GenerationContext, learning, critics: dict,
                 fitness: dict, best: dict) -> None:
        self.protocol, self.ctx, self.learning = protocol, ctx, learning
        self.critics, self.fitness, self.best = critics, fitness, best
        self.window_tasks: list = []
        self.walk_tasks: list = []
        self.stage = 0  # 0: critics learning, 1: windows offered, 2: walks offered or none
        self.results: dict = {}
        self.learner = None  # the next generation's TD updates, as its windows come in
        self._fed = 0  # windows handed to the learner, a prefix in task order

    def tasks(self, finished: dict) -> list | None:
        """The tasks to offer now, as (key, task), given the background results
        ``finished`` so far; None once nothing more will come."""
        if self.stage == 0:
            if not self.learning.done:
                return []
            self.stage = 1
            return self._windows()
        if self.stage == 1:
            self._feed(finished)
            if self._fed == len(self.window_tasks):
                self.stage = 2
                return self._walks([finished[("ahead", n)]
                                    for n in range(len(self.window_tasks))])
        return None if self.stage == 2 else []

    def _feed(self, finished: dict) -> None:
        """Hand the learner the windows finished so far, in task order."""
        while self._fed < len(self.window_tasks) and ("ahead", self._fed) in finished:
            self.learner.feed(self._fed, finished[("ahead", self._fed)])
            self._fed += 1

    def _windows(self) -> list:
        ctx = self.ctx
        self.pops = ctx.next_population(self.fitness) if ctx.next_population else None
        if self.pops is None or "partner" not in ctx.memory:
            self.stage = 2
            return []
        self.learning.join()  # done: re-raises its error, if any
        self.frozen = {a: self.critics[a].to_dict() for a in AGENTS}
        self.following = replace(ctx, generation=ctx.generation + 1)
        self.jobs = self.protocol._plan(self.following, self.pops, ctx.memory["partner"])
        self.window_tasks = self.protocol._window_tasks(self.following, self.jobs, self.frozen)
        self.learner = ctx.stream_learning({a: critic_from_dict(self.frozen[a]) for a in AGENTS},
                                           [job[0] for job in self.jobs],
                                           [task_key(t) for t in self.window_tasks])
        return [(("ahead", n), task) for n, task in enumerate(self.window_tasks)]

    def _walks(self, results: list) -> list:
        """The next race's walks of the next best pair, if it will be its one fresh
        candidate: not this race's incumbent or best, nor a pair walked before. With one
        fresh candidate the race numbers its walks in seed order."""
        following = self.following
        scores = self.protocol._reduce(following, self.jobs, results,
                                       self.pops[AGENTS[0]].shape[0])
        best = {a: self.pops[a][scores.order[a][0]] for a in AGENTS}
        key = pair_key(best)
        known = set(following.memory.get("validation", {})) | {
            pair_key(self.ctx.incumbent), pair_key(self.best)}
        if key in known:
            return []
        seeds = validation_seeds(following.config.seed, following.config.options.validation_seeds)
        self.walk_tasks = [rollout_task(following, best, self.frozen, seed,
                                        following.config.max_walk_time_s, n, record=n == 0,
                                        keep_transitions=False)
                           for n, seed in enumerate(seeds)]
        return [(("walk", n), task) for n, task in enumerate(self.walk_tasks)]

    def collect(self, results: dict) -> None:
        """Keep what finished, by ``task_key``."""
        if self.learner is not None:
            self._feed(results)
        window_keys = self.learner.keys if self.learner is not None else ()  # hashed once
        named = [(("ahead", n), k) for n, k in enumerate(window_keys)]
        named += [(("walk", n), task_key(t)) for n, t in enumerate(self.walk_tasks)]
        self.results = {key: results[name] for name, key in named if name in results}


class RobustProtocol:
    """Common scenarios, survival first, coevolution, validated champion (module doc)."""

    name = "robust"
    columns = ROBUST_COLUMNS
    optional_columns = DECIDED_COLUMNS
    _race = staticmethod(race)

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        partner = self._partner(ctx)
        jobs = self._plan(ctx, pops, partner)
        tasks = self._window_tasks(ctx, jobs, frozen)
        learner, learned_ahead = self._learner(ctx, jobs, tasks, frozen)
        t0 = time.perf_counter()
        results = ctx.map(tasks, on_result=learner.feed)  # TD updates as windows come in
        rollout_s = time.perf_counter() - t0
        for n, result in enumerate(results):  # whatever the map did not hand the learner
            learner.feed(n, result)
        learning = Adopted(learner, critics)  # joined beside the race at the latest
        scores = self._reduce(ctx, jobs, results, pops[AGENTS[0]].shape[0])
        best = {a: pops[a][scores.order[a][0]] for a in AGENTS}
        ahead = _WorkAhead(self, ctx, learning, critics, scores.fitness, best)
        t0 = time.perf_counter()
        try:
            chosen = self._candidates(ctx, pops, partner, scores, frozen, ahead)
        finally:
            validation_s = time.perf_counter() - t0
            critic_s = learning.join()
        row = self._row(ctx, scores, chosen)
        return GenerationOutcome(
            fitness=scores.fitness, champion=chosen.champion, row=row, success=row["success"],
            steps=sum(r.steps for r in results) + sum(w.steps for w in chosen.walks),
            episodes=len(results) + len(chosen.walks), trace=chosen.trace, ahead=ahead.results,
            learning_ahead=ahead.learner,
            timings={"rollout_s": rollout_s,
                     "rollout_compute_s": sum(r.compute_s for r in results),
                     "critic_update_s": critic_s, "windows_learned_ahead": learned_ahead,
                     "champion_s": validation_s,
                     "champion_compute_s": sum(w.compute_s for w in chosen.walks)})

    @staticmethod
    def _learner(ctx: GenerationContext, jobs: list, tasks: list, frozen: dict):
        """The learner of the critics' TD updates on this generation's windows, in task
        order as their results come in, on copies of the critics (``frozen``, as the
        generation found them) that the generation adopts: the last generation's learner
        of these very windows (``learning_ahead``), or a new one. Returns it and how many
        windows it had been handed before this generation began."""
        keys = tuple(task_key(t) for t in tasks)
        prior = ctx.learning_ahead
        if prior is not None and prior.keys == keys:
            return prior, prior.fed
        if prior is not None:
            prior.cancel()
        return ctx.stream_learning({a: critic_from_dict(frozen[a]) for a in AGENTS},
                                   [job[0] for job in jobs], keys), 0

    # ------------------------------------------------------------------ 1. plan
    @staticmethod
    def _window_tasks(ctx: GenerationContext, jobs: list, frozen: dict) -> list:
        """The pool tasks of the window rollouts ``jobs`` with the ``frozen`` critics."""
        window_ranges = ctx.config.window_disturbances_dict()
        return [rollout_task(ctx, genomes, frozen, seed, ctx.config.options.window_s, n,
                             disturbances=window_ranges)
                for n, (_, _, genomes, seed) in enumerate(jobs)]

    @staticmethod
    def _partner(ctx: GenerationContext) -> dict:
        """Whom each genome walks with: the other agent's best genome of last generation."""
        return ctx.memory.get("partner", ctx.incumbent)

    @staticmethod
    def _plan(ctx: GenerationContext, pops: dict, partner: dict) -> list[tuple]:
        """The window rollouts: (agent whose genome is scored, index, genomes, seed)."""
        cfg, g = ctx.config, ctx.generation
        seeds = scenario_seeds(cfg.seed, g, cfg.options.scenarios)
        jobs = []
        for agent in AGENTS:
            for i in range(pops[agent].shape[0]):
                genomes = {a: (pops[a][i] if a == agent else partner[a]) for a in AGENTS}
                jobs += [(agent, i, genomes, seed) for seed in seeds]
        return jobs

    # ------------------------------------------------------------------ 2. reduce
    def _reduce(self, ctx: GenerationContext, jobs: list, results: list,
                population: int) -> Scores:
        """One fitness per genome per agent, from its K windows."""
        windows = {a: [[] for _ in range(population)] for a in AGENTS}
        for (agent, i, _, _), r in zip(jobs, results):
            windows[agent][i].append(r)
        keys, critic_scores, survived = {}, {}, {}
        for a in AGENTS:
            keys[a], critic_scores[a], survived[a] = [], [], []
            for i, w in enumerate(windows[a]):
                mean_abs = fixed_order.mean([r.agents[a].mean_abs_r_hat for r in w])
                score = 1.0 / (mean_abs + FITNESS_EPSILON)
                keys[a].append(ranking_key(ctx.config.options, ctx.generation, a, w, score))
                critic_scores[a].append(score)
                survived[a].append(sum(not r.fell for r in w))
        fitness = {a: ranks(keys[a]) for a in AGENTS}
        order = {a: sorted(range(population), key=lambda i, a=a: (-fitness[a][i], i))
                 for a in AGENTS}
        decided = {a: deciding_shares(keys[a], RANKINGS[ctx.config.options.ranking])
                   for a in AGENTS}
        return Scores(fitness, critic_scores, survived, order, decided)

    # ------------------------------------------------------------------ 3. candidates
    def _candidates(self, ctx: GenerationContext, pops: dict, partner: dict,
                    scores: Scores, frozen: dict, ahead=None) -> Validation:
        """Validate the candidates (cached walks are not walked again) and choose."""
        cfg = ctx.config
        best = {a: pops[a][scores.order[a][0]] for a in AGENTS}
        candidates = [("incumbent", dict(ctx.incumbent)), ("both", dict(best))]
        ctx.memory["partner"] = {a: np.array(best[a], dtype=float) for a in AGENTS}
        unique, seen = [], set()
        for source, genomes in candidates:
            k = pair_key(genomes)
            if k not in seen:
                seen.add(k)
                unique.append((source, genomes, k))
        cache = ctx.memory.setdefault("validation", {})
        seeds = validation_seeds(cfg.seed, cfg.options.validation_seeds)
        fresh = [(genomes, k) for _, genomes, k in unique if k not in cache]
        walks, traces = self._race(ctx, fresh, seeds, frozen,
                                   [cache[k] for _, _, k in unique if k in cache],
                                   best_record(cache, RULE), ahead)
        for _, k in fresh:
            cache[k] = traces[k][1]
        index, successes, walked = select_champion(
            [cache[k] for _, _, k in unique], RULE, best_record(cache, RULE),
            start_floor=start_floor(ctx, cache))
        source, champion, key = unique[index]
        return Validation(source=source,
                          champion={a: np.array(champion[a], dtype=float) for a in AGENTS},
                          record=cache[key], successes=successes, walked_s=walked,
                          fresh=len(fresh), walks=walks,
                          trace=traces[key][0] if key in traces else None)

    # ------------------------------------------------------------------ 4. row
    @staticmethod
    def _row(ctx: GenerationContext, scores: Scores, chosen: Validation) -> dict:
        """The generation's generations.csv fields."""
        cfg, record = ctx.config, chosen.record
        seeds, scenarios = cfg.options.validation_seeds, cfg.options.scenarios
        walks = [ValidationWalk.from_list(w) for w in record]
        success = chosen.successes == seeds and smooth_enough(record)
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
                "mean_survived_x": fixed_order.mean(scores.survived[x]) / scenarios,
                "mean_survived_y": fixed_order.mean(scores.survived[y]) / scenarios,
                "best_survived_x": scores.survived[x][scores.order[x][0]] / scenarios,
                "best_survived_y": scores.survived[y][scores.order[y][0]] / scenarios,
                "validation_successes": chosen.successes, "validation_seeds": seeds,
                "validation_walk_time_s": chosen.walked_s, "champion_source": chosen.source,
                "candidates_walked": chosen.fresh,
                **{f"validation_{name}": fixed_order.mean([getattr(w, name) for w in walks])
                   for name in VALIDATION_FIGURES},
                **{f"decided_by_{field}_{p}": share for a, p in zip(AGENTS, PLANES)
                   for field, share in (scores.decided or {}).get(a, {}).items()}}
