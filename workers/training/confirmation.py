"""Confirming a challenger to the start on more seeds (``--confirmation-seeds C``).

Under ``--champion-floor start`` no champion walks fewer of the M validation seeds than the
start pair, but M = 16 seeds cannot tell a candidate that walks a few per cent fewer seeds
from one that walks as many, and the quality rules prefer, among those that tie, the one
that tracks best: the champions so chosen walk fewer held-out seeds than their start
(``experiments/start_walks.py``). Re-evaluating the final candidates is what pays when the
noise is high (Jin & Branke 2005). So a candidate chosen over the incumbent also walks the C
confirmation seeds, the validation stream's next seeds (M … M + C − 1, apart from every
training and held-out seed), and so does the start pair, once per run; the candidate takes
over only if it walks at least as many of all M + C seeds as the start. The walks are kept
per pair in the run's memory (``confirmation``), so none is walked twice, and they count in
the run's simulated seconds.
"""

from __future__ import annotations

import numpy as np

from biped_marl.env import AGENTS
from biped_marl.workers.training.generation import GenerationContext, rollout_task
from biped_marl.workers.evaluation.seeds import validation_seeds
from biped_marl.workers.training.validation import successes_of, walk_record


def remember_start(ctx: GenerationContext) -> None:
    """Keep the start pair's genomes in the run's memory (its first incumbent; only under
    confirmation, so that runs without it keep their checkpoints' bytes)."""
    if ctx.config.confirmation_seeds:
        ctx.memory.setdefault("start_genomes", {a: np.array(ctx.incumbent[a], dtype=float)
                                                for a in AGENTS})


def confirmation_seeds(run_seed: int, validation: int, confirmation: int) -> list[int]:
    """The C confirmation seeds: the validation stream's seeds after its first M."""
    return validation_seeds(run_seed, validation + confirmation)[validation:]


def confirm(ctx: GenerationContext, genomes: dict, key: str, cache: dict, critics: dict
            ) -> tuple[bool, list]:
    """Whether the challenger ``genomes`` (validation record ``cache[key]``) walks at least as
    many of the M + C seeds as the start pair, walking whichever of the two has no
    confirmation record yet; returns (confirmed, the walks). A start whose validation record
    is incomplete (the race dropped it, so it walked fewer seeds than the winner) confirms
    any challenger."""
    cfg = ctx.config
    start_key = ctx.memory["start_pair"]
    if len(cache.get(start_key, [])) < cfg.validation_seeds:
        return True, []
    seeds = confirmation_seeds(cfg.seed, cfg.validation_seeds, cfg.confirmation_seeds)
    kept = ctx.memory.setdefault("confirmation", {})
    todo = [(g, k) for g, k in ((genomes, key), (ctx.memory["start_genomes"], start_key))
            if k not in kept]
    tasks = [rollout_task(ctx, g, critics, s, cfg.max_walk_time_s, n * len(seeds) + m,
                          keep_transitions=False)
             for n, (g, _) in enumerate(todo) for m, s in enumerate(seeds)]
    walks = ctx.map(tasks) if tasks else []
    for n, (_, k) in enumerate(todo):
        kept[k] = [walk_record(w, cfg.champion) for w in walks[n * len(seeds):
                                                               (n + 1) * len(seeds)]]

    def walked(k: str) -> int:
        return successes_of(cache[k] + kept[k], cfg.champion)

    return walked(key) >= walked(start_key), list(walks)
