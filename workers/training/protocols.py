"""Fitness protocols: what a generation runs, how it scores genomes, and who is champion.

A protocol is the training loop's counterpart of EvoTorch's ``Problem``. The GA (``ask`` /
``tell``) and the worker pool know nothing of it. Per generation it says

- which rollouts run (as pool tasks),
- how their results reduce to one fitness per genome per agent,
- how the champion pair is chosen, and
- whether the run has succeeded.

Two ship:

- :class:`PaperProtocol` (recipe ``paper``): the paper's §5.3 loop as first built. Pair i
  of the two populations walks one window from its own reset seed; fitness is the critic's
  1/|r̂| with fallers capped below survivors; the champion is the argmax pair, walked once
  for 120 s; one 120 s walk is a success.
- :class:`RobustProtocol` (recipes ``robust``, the default, and ``law-start``): the same
  two populations and the same critics, made to generalise. Every evaluation of a
  generation sees the same K scenario seeds (common random numbers), with the task's
  pushes packed closer in time so that an 8 s window meets several; each genome walks with
  the other agent's best genome of the previous generation (cooperative coevolution,
  Potter & De Jong 1994); genomes rank by windows survived, then graded chatter and
  tracking in their plane, then time survived, then the critic's value; the champion is
  the better of the incumbent and the generation's best pair on M fixed validation seeds,
  and success means 120 s on all M of them, walked smoothly.
"""

from __future__ import annotations

from biped_marl.workers.training.generation import FitnessProtocol, GenerationContext, GenerationOutcome, rollout_task
from biped_marl.workers.training.paper_protocol import PaperProtocol
from biped_marl.workers.training.ranking import ranking_key, ranks, survival_key
from biped_marl.workers.training.robust_protocol import ROBUST_COLUMNS, RobustProtocol
from biped_marl.workers.training.validation import (RACE_SEEDS, SMOOTH_CHATTER_SHARE, ValidationWalk, pair_key,
                         select_champion, smooth_enough, walk_record)

_rollout_task = rollout_task  # the name the race's tests use

__all__ = ["FitnessProtocol", "GenerationContext", "GenerationOutcome", "PROTOCOLS", "PaperProtocol",
           "RACE_SEEDS", "ROBUST_COLUMNS", "RobustProtocol", "SMOOTH_CHATTER_SHARE",
           "ValidationWalk", "get_protocol", "pair_key", "ranking_key", "ranks",
           "rollout_task", "select_champion", "smooth_enough", "survival_key", "walk_record"]

PROTOCOLS = {"robust": RobustProtocol, "paper": PaperProtocol}
"""The fitness protocols by ``--protocol`` name. A new protocol is one module with a class
(``name``, ``columns``, ``generation(ctx, pops, critics) -> GenerationOutcome``) plus an entry
here, its options dataclass in ``recipes.OPTIONS`` and a recipe in ``recipes.RECIPES``."""


def get_protocol(name: str) -> FitnessProtocol:
    """A new instance of the protocol called ``name``."""
    if name not in PROTOCOLS:
        raise ValueError(f"unknown protocol {name!r}; expected one of {list(PROTOCOLS)}")
    return PROTOCOLS[name]()
