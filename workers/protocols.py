"""Fitness protocols: what a generation runs, how it scores genomes, and who is champion.

A protocol is the training loop's counterpart of EvoTorch's ``Problem``. The GA (``ask`` /
``tell``) and the worker pool know nothing of it. Per generation it says

- which rollouts run (as pool tasks),
- how their results reduce to one fitness per genome per agent,
- how the champion pair is chosen, and
- whether the run has succeeded.

Two ship:

- :class:`PaperProtocol` (``--protocol paper``): the paper's §5.3 loop as first built. Pair i
  of the two populations walks one window from its own reset seed; fitness is the critic's
  1/|r̂| with fallers capped below survivors; the champion is the argmax pair, walked once
  (or ``success_trials`` times) for 120 s; one 120 s walk is a success.
- :class:`RobustProtocol` (``--protocol robust``, the default): the same two populations and
  the same critics, made to generalise. Every evaluation of a generation sees the same K
  scenario seeds (common random numbers), with the task's pushes packed closer in time
  so that an 8 s window meets several; genomes rank by windows survived, then time
  survived, then the critic's 1/(mean|r̂| + ε); each genome walks with the other agent's
  best genome of the previous generation (cooperative coevolution, Potter & De Jong 1994;
  ``partner = "champion"``: with its validated champion); the champion is the best of the
  candidates (the incumbent, each generation's best pair, and with ``validation_top_k``
  the top genomes with their partners) on M fixed validation seeds, and success means
  120 s on all M of them.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from biped_marl import fixed_order

from .evaluation import AGENTS, FITNESS_EPSILON
from .pool import SequentialStream
from .seeds import CHAMPION, RESET, derived_seed, scenario_seeds, validation_seeds

RACE_SEEDS = 2
"""Validation seeds walked per racing round (see ``RobustProtocol._race``)."""
ROBUST_COLUMNS = [
    "mean_survived_x", "mean_survived_y", "best_survived_x", "best_survived_y",
    "validation_successes", "validation_seeds", "validation_walk_time_s",
    "champion_source", "candidates_walked"]
"""generations.csv columns the robust protocol adds after the pinned ones."""


@dataclass
class GenerationContext:
    """What a protocol may use in one generation."""

    config: object
    """The run's TrainConfig."""
    generation: int
    """0-based generation index."""
    actor_kind: str
    """Actor kind of both agents' genomes."""
    map: object
    """Runs a list of pool tasks, returning results in task order."""
    incumbent: dict
    """The champion pair so far (agent -> genome)."""
    memory: dict
    """Protocol state carried across generations and checkpoints (plain data)."""
    learn: object
    """``learn(critic, transitions)``: TD updates in order."""
    stream: object = None
    """``stream()``: a pool TaskStream (context manager) for the validation race; None: a
    SequentialStream on ``map``, one walk at a time."""


@dataclass
class GenerationOutcome:
    """What a generation gives the training loop."""

    fitness: dict
    """agent -> (P,) fitness for ``GA.tell`` (higher is better)."""
    champion: dict
    """agent -> genome of the new champion pair."""
    row: dict
    """generations.csv fields of this generation (the loop adds the running totals)."""
    success: bool
    """Whether the run has succeeded this generation."""
    steps: int
    """Control steps simulated."""
    episodes: int
    """Walks started."""
    trace: dict | None = None
    """A ZMP trace of the champion, if one was recorded."""
    timings: dict = field(default_factory=dict)
    """Wall-time split (s)."""


def _rollout_task(ctx: GenerationContext, genomes: dict, critics: dict, seed: int,
                  max_time_s: float, index: int, record: bool = False,
                  disturbances: dict | None = None, keep_transitions: bool = True) -> tuple:
    kwargs = {"actor_kind": ctx.actor_kind, "genomes": genomes, "critics": critics,
              "seed": seed, "max_time_s": max_time_s, "index": index, "record": record}
    if disturbances is not None:
        kwargs["disturbances"] = disturbances
    if not keep_transitions:  # a walk no critic learns from: do not ship its transitions
        kwargs["keep_transitions"] = False
    return ("rollout", kwargs)


class PaperProtocol:
    """The paper's protocol as first built, kept bit for bit (a golden run guards it)."""

    name = "paper"
    columns: list[str] = []

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        cfg, g = ctx.config, ctx.generation
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        tasks = [_rollout_task(ctx, {a: pops[a][i] for a in AGENTS}, frozen,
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
            _rollout_task(ctx, champion, {a: critics[a].to_dict() for a in AGENTS}, seed,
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


def pair_key(genomes: dict) -> str:
    """A stable key of a genome pair (its float64 bytes), for the validation cache."""
    h = hashlib.sha256()
    for a in AGENTS:
        h.update(np.asarray(genomes[a], dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


def survival_key(windows: list) -> tuple[int, float]:
    """(windows survived, time survived in s): the first two keys of the robust ranking."""
    survived = sum(not w.fell for w in windows)
    walked = fixed_order.fsum([w.walk_time_s for w in windows])
    return survived, walked


SMOOTH_CHATTER_SHARE = 0.25
"""champion "smooth": a success also needs the champion's validation walks to chatter on at
most this share of their steps in each plane (``workers.quality``)."""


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


def successes_of(record: list) -> int:
    """Validation seeds walked 120 s in a cached record (a list of walk lists)."""
    return sum(bool(w[1]) for w in record)


def tracking_error_m(walks: list[ValidationWalk]) -> float:
    """Mean over the walks of the sum of both planes' RMS ZMP errors (m); NaN-free records
    only (a record without quality figures counts as +inf: never preferred for it)."""
    values = [w.zmp_rms_x_m + w.zmp_rms_y_m for w in walks]
    if not values or any(math.isnan(v) for v in values):
        return math.inf
    return fixed_order.mean(values)


def select_champion(records: list[list], rule: str = "validated") -> tuple[int, int, float]:
    """The best candidate on validation; ``records[c]`` holds one walk list per validation
    seed (``ValidationWalk``'s list form). ``validated``: most seeds succeeded, then the
    longest total walk, then the earliest in the list (the incumbent comes first);
    ``smooth``: most seeds succeeded, then the smallest mean RMS ZMP tracking error of its
    walks (both planes), then the longest total walk, then the earliest. Returns (index,
    successes, total walk time in s)."""
    if not records:
        raise ValueError("select_champion needs at least one candidate")
    keys = []
    for n, r in enumerate(records):
        walks = [ValidationWalk.from_list(w) for w in r]
        walked = fixed_order.fsum([w.walk_time_s for w in walks])
        quality = (-tracking_error_m(walks),) if rule == "smooth" else ()
        keys.append((successes_of(r), *quality, walked, -n))
    best = max(keys)
    return -best[-1], best[0], best[-2]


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
    return record if rule == "smooth" else record[:4]


def ranking_key(cfg, generation: int, agent: str, windows: list, critic_score: float
                ) -> tuple:
    """The robust ranking key of one genome from its K windows (higher is better).

    - ``survival``: windows survived, time survived, then the critic's 1/(mean|r̂| + ε);
    - ``value``: windows survived, time survived, then the critic's mean value v(x) over the
      states walked: its estimate of the discounted reinforcement those states earn, which
      under Table 4 penalises tracking error and its rate;
    - ``tracking``: windows survived, time survived, then the measured Table 4
      reinforcement, averaged (no critic: the ablation of ``value``);
    - ``critic``: the paper's per-window 1/|r̂| with the faller cap, averaged.

    Before ``critic_warmup_generations`` the critic's third key is 0 (ties).
    """
    if cfg.ranking == "critic":
        return (fixed_order.mean([r.agents[agent].fitness for r in windows]),)
    use_critic = generation >= cfg.critic_warmup_generations
    if cfg.ranking == "survival":
        third = critic_score if use_critic else 0.0
    elif cfg.ranking == "value":
        third = fixed_order.mean([r.agents[agent].mean_value for r in windows]) \
            if use_critic else 0.0
    else:  # tracking
        third = fixed_order.mean([r.agents[agent].mean_tracking_reward for r in windows])
    return (*survival_key(windows), third)


def ranks(keys: list[tuple]) -> np.ndarray:
    """Fitness values that order genomes as ``keys`` do (equal keys, equal fitness)."""
    distinct = sorted(set(keys))
    position = {k: i for i, k in enumerate(distinct)}
    return np.array([float(position[k]) for k in keys])


class RobustProtocol:
    """Common scenarios, survival first, coevolution, validated champion (module doc)."""

    name = "robust"
    columns = ROBUST_COLUMNS

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        cfg, g = ctx.config, ctx.generation
        frozen = {a: critics[a].to_dict() for a in AGENTS}
        population = pops[AGENTS[0]].shape[0]
        # whom each genome walks with: the validated champion, or last generation's best
        partner = ctx.memory.get("partner", ctx.incumbent) if cfg.partner == "best" \
            else ctx.incumbent
        # --- which rollouts: (evaluated agent, genome index, scenario) ---------------------
        jobs = []  # (agent whose genome is scored, index, genomes, seed)
        for agent_index, agent in enumerate(AGENTS):
            if cfg.pairing == "index" and agent_index > 0:
                break
            for i in range(population):
                if cfg.pairing == "coevolution":
                    genomes = {a: (pops[a][i] if a == agent else partner[a])
                               for a in AGENTS}
                    key = (agent_index, i)
                else:
                    genomes = {a: pops[a][i] for a in AGENTS}
                    key = (i,)
                seeds = (scenario_seeds(cfg.seed, g, cfg.scenarios) if cfg.common_seeds
                         else scenario_seeds(cfg.seed, g, cfg.scenarios, *key))
                for seed in seeds:
                    jobs.append((agent, i, genomes, seed))
        window_ranges = cfg.window_disturbances_dict()
        tasks = [_rollout_task(ctx, genomes, frozen, seed, cfg.window_s, n,
                               disturbances=window_ranges)
                 for n, (_, _, genomes, seed) in enumerate(jobs)]
        t0 = time.perf_counter()
        results = ctx.map(tasks)
        rollout_s = time.perf_counter() - t0
        # --- reduce: one fitness per genome per agent ---------------------------------------
        windows = {a: [[] for _ in range(population)] for a in AGENTS}
        for (agent, i, _, _), r in zip(jobs, results):
            scored = AGENTS if cfg.pairing == "index" else (agent,)
            for a in scored:
                windows[a][i].append(r)
        keys, critic_scores, survived = {}, {}, {}
        for a in AGENTS:
            keys[a], critic_scores[a], survived[a] = [], [], []
            for i in range(population):
                w = windows[a][i]
                mean_abs = fixed_order.mean([r.agents[a].mean_abs_r_hat for r in w])
                score = 1.0 / (mean_abs + FITNESS_EPSILON)
                keys[a].append(ranking_key(cfg, g, a, w, score))
                critic_scores[a].append(score)
                survived[a].append(sum(not r.fell for r in w))
        fitness = {a: ranks(keys[a]) for a in AGENTS}
        # --- critics learn from their own agent's evaluations, in task order ------------------
        t0 = time.perf_counter()
        for (agent, _, _, _), r in zip(jobs, results):
            for a in (AGENTS if cfg.pairing == "index" else (agent,)):
                ctx.learn(critics[a], r.agents[a].transitions)
        critic_s = time.perf_counter() - t0
        # --- champion: validated on M fixed seeds ---------------------------------------------
        order = {a: sorted(range(population), key=lambda i, a=a: (-fitness[a][i], i))
                 for a in AGENTS}
        best = {a: pops[a][order[a][0]] for a in AGENTS}
        candidates: list[tuple[str, dict]] = []
        if cfg.champion == "argmax":
            candidates.append(("both", dict(best)))
        else:
            candidates.append(("incumbent", dict(ctx.incumbent)))
            x, y = AGENTS
            for i in order[x][:cfg.validation_top_k]:
                candidates.append(("x", {x: pops[x][i], y: partner[y]}))
            for i in order[y][:cfg.validation_top_k]:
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
        t0 = time.perf_counter()
        fresh = [(genomes, k) for _, genomes, k in unique if k not in cache]
        walks, traces = self._race(ctx, fresh, seeds, frozen,
                                   [cache[k] for _, _, k in unique if k in cache])
        for _, k in fresh:
            cache[k] = traces[k][1]
        validation_s = time.perf_counter() - t0
        best_index, successes, walked = select_champion([cache[k] for _, _, k in unique],
                                                        cfg.champion)
        source, champion, champion_key = unique[best_index]
        champion = {a: np.array(champion[a], dtype=float) for a in AGENTS}
        record = cache[champion_key]
        success = successes == len(seeds) and (cfg.champion != "smooth"
                                               or smooth_enough(record))
        row = {"best_fitness_x": critic_scores["agent_x"][order["agent_x"][0]],
               "best_fitness_y": critic_scores["agent_y"][order["agent_y"][0]],
               "mean_fitness_x": fixed_order.mean(critic_scores["agent_x"]),
               "mean_fitness_y": fixed_order.mean(critic_scores["agent_y"]),
               "champion_walk_time_s": walked / len(record),
               "champion_distance_m": fixed_order.mean(
                   [ValidationWalk.from_list(w).distance_m for w in record]),
               "champion_planned_distance_m": fixed_order.mean(
                   [ValidationWalk.from_list(w).planned_distance_m for w in record]),
               "champion_fell": successes < len(seeds), "champion_successes": successes,
               "success": success,
               "mean_survived_x": fixed_order.mean(survived["agent_x"]) / cfg.scenarios,
               "mean_survived_y": fixed_order.mean(survived["agent_y"]) / cfg.scenarios,
               "best_survived_x": survived["agent_x"][order["agent_x"][0]] / cfg.scenarios,
               "best_survived_y": survived["agent_y"][order["agent_y"][0]] / cfg.scenarios,
               "validation_successes": successes, "validation_seeds": len(seeds),
               "validation_walk_time_s": walked, "champion_source": source,
               "candidates_walked": len(fresh)}
        return GenerationOutcome(
            fitness=fitness, champion=champion, row=row, success=row["success"],
            steps=sum(r.steps for r in results) + sum(w.steps for w in walks),
            episodes=len(results) + len(walks),
            trace=traces[champion_key][0] if champion_key in traces else None,
            timings={"rollout_s": rollout_s,
                     "rollout_compute_s": sum(r.compute_s for r in results),
                     "critic_update_s": critic_s, "champion_s": validation_s,
                     "champion_compute_s": sum(w.compute_s for w in walks)})

    @staticmethod
    def _race(ctx: GenerationContext, fresh: list, seeds: list, critics: dict,
              known: list) -> tuple[list, dict]:
        """Walk the fresh candidates on the validation seeds, RACE_SEEDS at a time, and drop
        a candidate as soon as it cannot win: its successes plus the seeds left fall short of
        the successes some candidate already has. Exact (a dropped candidate could never be
        champion, now or later, as the champion's record never gets worse).

        The next round's walks are queued while the current round finishes, so no worker
        idles at a round's end; decisions use complete rounds only, so the records, the
        walks counted and their order are those of a round-by-round race, and a queued walk
        of a dropped candidate is discarded (wasted work, never counted). Returns the walks
        and, per candidate key, (trace of its first walk, its record)."""
        rounds = [seeds[s:s + RACE_SEEDS] for s in range(0, len(seeds), RACE_SEEDS)]
        records = {k: [] for _, k in fresh}
        traces: dict = {}
        walks_all: list = []
        floor = max((successes_of(r) for r in known), default=0)
        active = list(range(len(fresh)))
        done: dict = {}
        with (ctx.stream() if ctx.stream is not None else SequentialStream(ctx.map)) as stream:
            def queue_round(r: int) -> None:
                for c in active:
                    for m, seed in enumerate(rounds[r]):
                        stream.put((c, r, m), _rollout_task(
                            ctx, fresh[c][0], critics, seed, ctx.config.max_walk_time_s,
                            len(done) + stream.pending, record=r == 0 and m == 0,
                            keep_transitions=False))

            for r in range(min(2, len(rounds))):
                queue_round(r)
            for r, batch in enumerate(rounds):
                if not active:
                    break
                need = [(c, r, m) for c in active for m in range(len(batch))]
                while any(key not in done for key in need):
                    key, result = stream.next()
                    done[key] = result
                for c in active:
                    mine = [done[(c, r, m)] for m in range(len(batch))]
                    walks_all += mine
                    k = fresh[c][1]
                    if r == 0:
                        traces[k] = mine[0].trace
                    records[k] += [walk_record(w, ctx.config.champion) for w in mine]
                left = len(seeds) - RACE_SEEDS * r - len(batch)
                floor = max([floor] + [successes_of(records[fresh[c][1]]) for c in active])
                active = [c for c in active
                          if successes_of(records[fresh[c][1]]) + left >= floor]
                kept = set(active)
                stream.drop(lambda key: key[0] not in kept)
                if active and r + 2 < len(rounds):
                    queue_round(r + 2)
        return walks_all, {k: (traces.get(k), records[k]) for _, k in fresh}


PROTOCOLS = {"robust": RobustProtocol, "paper": PaperProtocol}
"""The fitness protocols by ``--protocol`` name: a new protocol is a class with ``name``,
``columns`` and ``generation(ctx, pops, critics)`` plus an entry here (and its defaults in
``config.PROTOCOL_DEFAULTS``)."""


def get_protocol(name: str):
    """A new instance of the protocol called ``name``."""
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol {name!r}; expected one of {list(PROTOCOLS)}")
    return PROTOCOLS[name]()
