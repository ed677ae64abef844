"""Named, frozen training recipes: a protocol and its options, under a name and a version.

A run records its recipe as ``name@version`` plus any explicit overrides, so a recorded
command means the same thing forever: a recipe's options never change under its version; a
new set of options is a new version (or a new name). A new recipe is one entry in
``RECIPES``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

from biped_marl.workers.training.paper_protocol import PaperOptions
from biped_marl.workers.training.robust_options import RobustOptions

OPTIONS = {"paper": PaperOptions, "robust": RobustOptions}
"""The options dataclass of each protocol (``workers.training.protocols.PROTOCOLS``)."""


@dataclass(frozen=True)
class Recipe:
    """A protocol with its options, under a name and a version."""

    name: str
    """What a user types (``--recipe``)."""
    version: int
    """Bumped, never reused, when the options change."""
    protocol: str
    """The fitness protocol that runs it ("paper" or "robust")."""
    options: PaperOptions | RobustOptions
    """What the protocol computes with."""
    summary: str
    """One line for ``gafrl-train --help`` and the docs."""

    @property
    def key(self) -> str:
        """``name@version``, as run folders record it."""
        return f"{self.name}@{self.version}"


RECIPES = (
    Recipe("paper", 1, "paper", PaperOptions(),
           "the paper's §5.3 loop as first built: population 100, pair i walks one 6 s window, "
           "the critic's 1/|r̂| is the fitness, stop at the first 120 s walk"),
    Recipe("robust", 1, "robust", RobustOptions(),
           "the default: the paper's system (Table 3's expert rules improved by the GA and "
           "each agent's critic), ranked by windows survived, then chatter and tracking "
           "grades, then the critic's value; the champion validated on 16 seeds"),
    Recipe("law-start", 1, "robust",
           RobustOptions(ranking="graded-margin-capped", fuzzy_surface="odd", start="law",
                         champion_floor="start", champion_shrink=0.25),
           "the \"started at the answer\" baseline: the search starts at the law (3, 1) on a "
           "mirrored surface, keeps no champion below that start, and returns a quarter of "
           "the champion's departure from it"),
)
"""Every recipe, oldest first within a name."""

DEFAULT_RECIPES = {"robust": "robust", "paper": "paper"}
"""The recipe a run takes when none is named, by protocol (GA types: robust; FRL: paper)."""


def get_recipe(name: str) -> Recipe:
    """The recipe ``name@version``, or the newest version of ``name``; ValueError naming
    the recipes otherwise."""
    base, _, version = str(name).partition("@")
    found = [r for r in RECIPES if r.name == base and (not version or str(r.version) == version)]
    if not found:
        known = ", ".join(r.key for r in RECIPES)
        raise ValueError(f"recipe must be one of {known} (or a name without @version for "
                         f"its newest), got {name!r}")
    return max(found, key=lambda r: r.version)


def option_names(protocol: str) -> tuple[str, ...]:
    """The option fields of ``protocol``."""
    return tuple(f.name for f in fields(OPTIONS[protocol]))


def all_option_names() -> tuple[str, ...]:
    """Every option field of every protocol, each once (robust's first)."""
    names = list(option_names("robust"))
    names += [n for n in option_names("paper") if n not in names]
    return tuple(names)


def apply_overrides(recipe: Recipe, overrides: dict) -> PaperOptions | RobustOptions:
    """The recipe's options with ``overrides`` (option name -> value) applied; ValueError
    naming an override that the recipe's protocol has no option for."""
    known = option_names(recipe.protocol)
    unknown = sorted(set(overrides) - set(known))
    if unknown:
        raise ValueError(f"recipe {recipe.key} (protocol {recipe.protocol}) has no option "
                         f"{', '.join(unknown)}; its options are {', '.join(known)}")
    return replace(recipe.options, **overrides)


def closest_recipe(protocol: str, options: dict) -> tuple[Recipe, dict]:
    """The recipe of ``protocol`` whose options differ from ``options`` in the fewest fields
    (the newest on a tie), and those differences as overrides."""
    best = None
    for recipe in RECIPES:
        if recipe.protocol != protocol:
            continue
        mine = asdict(recipe.options)
        diff = {k: v for k, v in options.items() if mine[k] != v}
        if best is None or len(diff) < len(best[1]) or (
                len(diff) == len(best[1]) and recipe.name == best[0].name):
            best = (recipe, diff)
    return best
