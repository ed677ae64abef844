"""The options of the robust protocol (``workers.training.robust_protocol``), which it owns
as EvoTorch's algorithms own theirs. A recipe (``workers.training.recipes``) fixes them by
name; the reasoning behind the values is in docs/training.md and docs/experiments/."""

from __future__ import annotations

import math
from dataclasses import dataclass

from biped_marl.agents.agent_types import SURFACES
from biped_marl.agents.paper import CROSSOVER_PROBABILITY

from biped_marl.workers.training.ranking import RANKINGS

FLOORS = ("none", "start")
"""Values of ``champion_floor``."""
START_CHOICES = ("table3", "law")
"""Values of ``start`` (``agent_types.STARTS`` has them, and more that no recipe keeps)."""


def check_number(owner: str, name: str, value, low: float, *, integer: bool = False,
                 above: bool = False, high: float | None = None) -> None:
    """ValueError naming ``owner.name`` unless ``value`` is a finite number >= ``low`` (> with
    ``above``; an integer with ``integer``; at most ``high`` when given)."""
    kind = int if integer else (int, float)
    ok = isinstance(value, kind) and not isinstance(value, bool) and math.isfinite(value) \
        and (value > low if above else value >= low) and (high is None or value <= high)
    if not ok:
        what = "an integer" if integer else "a number"
        bound = f"> {low}" if above else f">= {low}"
        bound += f" and <= {high}" if high is not None else ""
        raise ValueError(f"{owner}.{name} must be {what} {bound}, got {value!r}")


def check_choice(owner: str, name: str, value, allowed) -> None:
    """ValueError naming ``owner.name`` unless ``value`` is one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"{owner}.{name} must be one of {list(allowed)}, got {value!r}")


@dataclass(frozen=True)
class RobustOptions:
    """What the robust protocol computes with (one line per option; docs/training.md)."""

    population: int = 20
    """GA population per agent (the CMA-ES baseline's λ)."""
    window_s: float = 8.0
    """Length of a GA evaluation window W (s)."""
    crossover_probability: float = CROSSOVER_PROBABILITY
    """GA crossover probability (§5.1: 0.9)."""
    mutation_probability: float = 0.8
    """Probability that a child is mutated at one site."""
    mutation_range: float = 3.0
    """A mutation adds U(−range, range) gene scales."""
    init_noise: float = 3.0
    """Spread of the start population around the start, in gene scales (CMA-ES: σ0)."""
    window_push_interval_s: float = 2.0
    """Pushes in the windows come every U(I/2, I) s (s); 0 keeps the task's own timing."""
    scenarios: int = 6
    """K scenario seeds per generation, the same for every evaluation."""
    validation_seeds: int = 16
    """M validation seeds, fixed for the run; success is 120 s on all M, smoothly."""
    ranking: str = "graded-tracking"
    """How genomes rank (``ranking.RANKINGS``): survival, chatter and tracking grades, value."""
    critic_warmup_generations: int = 0
    """Generations in which the critic's key does not count in the ranking."""
    fuzzy_surface: str = "free"
    """Fuzzy actors: "free" (the paper's ASN) or "odd" (centres mirrored about zero)."""
    start: str = "table3"
    """Where the search starts: "table3" (§5.1: the expert's rules) or "law" (the law (3, 1))."""
    champion_floor: str = "none"
    """"start": no champion walks fewer validation seeds than the start pair; "none"."""
    champion_shrink: float = 1.0
    """Share f of the champion's departure from the start that the run returns (1: all)."""
    stop_on_success: bool = False
    """Stop at the first successful generation (else train for the whole budget)."""

    def __post_init__(self) -> None:
        owner = "RobustOptions"
        for name in ("population", "scenarios", "validation_seeds"):
            check_number(owner, name, getattr(self, name), 1, integer=True)
        check_number(owner, "critic_warmup_generations", self.critic_warmup_generations, 0,
                     integer=True)
        check_number(owner, "window_s", self.window_s, 0, above=True)
        check_number(owner, "window_push_interval_s", self.window_push_interval_s, 0)
        check_number(owner, "champion_shrink", self.champion_shrink, 0, above=True, high=1)
        check_choice(owner, "ranking", self.ranking, RANKINGS)
        check_choice(owner, "fuzzy_surface", self.fuzzy_surface, SURFACES)
        check_choice(owner, "start", self.start, START_CHOICES)
        check_choice(owner, "champion_floor", self.champion_floor, FLOORS)
        if not isinstance(self.stop_on_success, bool):
            raise ValueError(f"{owner}.stop_on_success must be true or false, got "
                             f"{self.stop_on_success!r}")

    def window_disturbances(self, task: dict) -> dict | None:
        """The disturbance ranges of the GA's windows from the task's (``DisturbanceConfig``
        as a dict), or None when the windows meet the task itself."""
        if not self.window_push_interval_s:
            return None
        spacing = (self.window_push_interval_s / 2, float(self.window_push_interval_s))
        return {**task, "push_first_s": spacing, "push_interval_s": spacing}
