"""What defines one training run (``TrainConfig``), validated before Ray starts.

A run is an agent type, a seed and a recipe (``workers.training.recipes``) with any explicit
overrides of the recipe's options, plus where it runs, for how long, and on which env.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from functools import cached_property

from biped_marl.agents.agent_types import actor_kind, get_agent_type
from biped_marl.agents.ga import GAConfig
from biped_marl.agents.paper import SUCCESS_WALK_TIME_S
from biped_marl.workers.pool.envs import env_config_from_dict
from biped_marl.workers.training.recipes import (DEFAULT_RECIPES, Recipe, apply_overrides,
                                                 get_recipe)
from biped_marl.workers.training.robust_options import check_number

NON_RESULT_FIELDS = frozenset({"workers", "address", "out", "max_generations",
                               "max_sim_seconds", "reference_cache", "trace_digits"})
"""TrainConfig fields that say where and how long a run executes, not what it computes."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run (``gafrl-train`` parses into this; docs/training.md)."""

    agent_type: str = "gafrl-c"
    """Agent type (``--agent``; ``agents.agent_types.AGENT_TYPES``)."""
    seed: int = 0
    """Run seed: every random stream of the run derives from it."""
    recipe: str | None = None
    """Training recipe, ``name`` or ``name@version``; None: robust (FRL types: paper)."""
    overrides: dict = field(default_factory=dict)
    """Options of the recipe set explicitly (option name -> value)."""
    workers: int | None = None
    """Ray actors; None: 2 on a local Ray, the cluster's CPUs when joining one."""
    address: str | None = None
    """Ray cluster to join (host:port or "auto"); None starts a local Ray."""
    out: str = "results/run"
    """Run folder."""
    max_sim_seconds: float = 56000.0
    """Training budget (simulated s); the last generation may overshoot it by one."""
    max_generations: int = 100
    """Stop after this many generations (iterations) at most."""
    held_out_seeds: int = 50
    """Held-out seeds (120 s walks) on which the champion and the references are judged."""
    reference_cache: str | None = None
    """Folder caching the references' held-out walks; None: the run folder."""
    trace_digits: int = 6
    """Significant digits of the ZMP traces written (17 keeps every bit)."""
    disturbances: str = "default"
    """Disturbance preset of the env: default, hard or none."""
    control_hz: int = 60
    """Env control rate (Hz)."""
    max_walk_time_s: float = SUCCESS_WALK_TIME_S
    """Length of a champion, validation or held-out walk (s; §5.3: 120)."""
    feedback: str | None = None
    """Evaluative feedback; None takes the agent type's (a contradiction is an error)."""

    def __post_init__(self) -> None:
        spec = get_agent_type(self.agent_type)  # raises on an unknown type
        recipe = get_recipe(self.recipe if self.recipe is not None else DEFAULT_RECIPES[
            "paper" if spec.learning == "frl" else "robust"])
        if not isinstance(self.overrides, dict):
            raise ValueError(f"overrides must be a dict of option name -> value, got "
                             f"{type(self.overrides).__name__}")
        options = apply_overrides(recipe, self.overrides)
        mine = asdict(recipe.options)
        object.__setattr__(self, "recipe", recipe.key)
        object.__setattr__(self, "overrides", {k: v for k, v in sorted(self.overrides.items())
                                               if mine[k] != v})
        self.__dict__["options"] = options
        self._check_type(spec, recipe)
        self._check_run()
        self.ga_config()  # population and probabilities
        env_config_from_dict(self.env_config_dict())  # the env the workers will build

    def _check_type(self, spec, recipe: Recipe) -> None:
        """What the agent type accepts of the recipe."""
        if spec.learning == "frl" and recipe.protocol != "paper":
            raise ValueError(f"agent type {self.agent_type!r} learns online and accepts only "
                             f"a paper-protocol recipe, got {recipe.key}")
        if spec.search == "cmaes" and recipe.protocol != "robust":
            raise ValueError(f"agent type {self.agent_type!r} is the robust protocol's CMA-ES "
                             f"baseline and accepts only a robust recipe, got {recipe.key}")
        if self.feedback is not None and self.feedback != spec.feedback:
            raise ValueError(f"--feedback {self.feedback!r} contradicts agent type "
                             f"{self.agent_type!r}, whose feedback is {spec.feedback!r}")
        if recipe.protocol != "robust":
            return
        o = self.options
        if o.fuzzy_surface != "free" and spec.actor != "fuzzy":
            raise ValueError(f"fuzzy_surface {o.fuzzy_surface!r} shapes a fuzzy actor; agent "
                             f"type {self.agent_type!r} keeps 'free'")
        searched = spec.learning == "ga" and spec.actor in ("fuzzy", "linear")
        for name, neutral in (("start", "table3"), ("champion_shrink", 1.0)):
            if getattr(o, name) != neutral and not searched:
                raise ValueError(f"{name} {getattr(o, name)!r} applies to the population-"
                                 f"searched fuzzy and linear actors; agent type "
                                 f"{self.agent_type!r} keeps {neutral!r}")

    def _check_run(self) -> None:
        """The fields that say where, how long and on which env."""
        check_number("TrainConfig", "seed", self.seed, 0, integer=True)
        check_number("TrainConfig", "held_out_seeds", self.held_out_seeds, 1, integer=True)
        check_number("TrainConfig", "max_generations", self.max_generations, 1, integer=True)
        check_number("TrainConfig", "max_sim_seconds", self.max_sim_seconds, 0, above=True)
        check_number("TrainConfig", "max_walk_time_s", self.max_walk_time_s, 0, above=True)
        check_number("TrainConfig", "trace_digits", self.trace_digits, 1, integer=True)
        if self.workers is not None:
            check_number("TrainConfig", "workers", self.workers, 1, integer=True)
        from biped_marl.tasks import PRESETS
        if self.disturbances not in PRESETS:
            raise ValueError(f"disturbances must be one of {sorted(PRESETS)}, got "
                             f"{self.disturbances!r}")

    @cached_property
    def options(self):
        """The recipe's options with the overrides applied (set on construction)."""
        return apply_overrides(get_recipe(self.recipe), self.overrides)

    @property
    def protocol(self) -> str:
        """The recipe's fitness protocol ("paper" or "robust")."""
        return get_recipe(self.recipe).protocol

    @property
    def agent_spec(self):
        """The AgentType named by ``agent_type`` (actor, critic, search, feedback)."""
        return get_agent_type(self.agent_type)

    @property
    def actor_kind(self) -> str:
        """The actor kind the run's genomes decode into (``fuzzy_surface`` applied)."""
        return actor_kind(self.agent_spec, getattr(self.options, "fuzzy_surface", "free"))

    @property
    def start(self) -> str:
        """Where the search starts ("table3" under the paper protocol)."""
        return getattr(self.options, "start", "table3")

    def ga_config(self) -> GAConfig:
        """The GA's parameters (validated by GAConfig)."""
        o = self.options
        return GAConfig(population=o.population, crossover_probability=o.crossover_probability,
                        mutation_probability=o.mutation_probability,
                        mutation_range=o.mutation_range, init_noise=o.init_noise)

    def env_config_dict(self) -> dict:
        """Plain dict from which every worker builds the same env."""
        from biped_marl.tasks import PRESETS
        return {"feedback": self.agent_spec.feedback,
                "disturbances": PRESETS[self.disturbances].to_dict(),
                "control_hz": self.control_hz, "max_walk_time_s": self.max_walk_time_s}

    def window_disturbances_dict(self) -> dict | None:
        """Disturbance ranges of the GA's windows, or None for the task's own."""
        from biped_marl.tasks import PRESETS
        return self.options.window_disturbances(PRESETS[self.disturbances].to_dict())

    def to_dict(self) -> dict:
        """Plain dict, for config.json: the fields, the recipe by ``name@version``."""
        return {f.name: (dict(self.overrides) if f.name == "overrides"
                         else getattr(self, f.name)) for f in fields(self)}

    def command(self) -> list[str]:
        """The equivalent ``gafrl-train`` command line (every field not at its default)."""
        from biped_marl.workers.training.options_cli import command_line
        return command_line(self)

    def pool_workers(self) -> int | None:
        """Actors to start: ``workers``, else 2 locally or None (the cluster's CPUs)."""
        if self.workers is not None:
            return self.workers
        return None if self.address else 2

    def result_affecting(self) -> dict:
        """What the run computes with, resolved: all fields but where and how long it runs,
        with the recipe's options in full (a resume must keep every one)."""
        out = {k: v for k, v in self.to_dict().items()
               if k not in NON_RESULT_FIELDS and k not in ("recipe", "overrides")}
        return {**out, "protocol": self.protocol, **asdict(self.options)}


def train_config(**values) -> TrainConfig:
    """A TrainConfig from its fields and the recipe's options by name (each option becomes
    an override); ``protocol`` names the protocol's default recipe."""
    from biped_marl.workers.training.recipes import all_option_names

    names = {f.name for f in fields(TrainConfig)}
    options = set(all_option_names())
    unknown = sorted(set(values) - names - options - {"protocol"})
    if unknown:
        raise ValueError(f"unknown TrainConfig field or recipe option: {', '.join(unknown)}")
    protocol = values.pop("protocol", None)
    if protocol is not None:
        if protocol not in DEFAULT_RECIPES:
            raise ValueError(f"protocol must be one of {sorted(DEFAULT_RECIPES)}, got "
                             f"{protocol!r}")
        if values.get("recipe") is None:
            values["recipe"] = DEFAULT_RECIPES[protocol]
        elif get_recipe(values["recipe"]).protocol != protocol:
            raise ValueError(f"recipe {values['recipe']!r} runs the "
                             f"{get_recipe(values['recipe']).protocol} protocol, not "
                             f"{protocol!r}")
    overrides = dict(values.pop("overrides", None) or {})
    overrides.update({k: values.pop(k) for k in list(values) if k in options - names})
    return TrainConfig(**values, overrides=overrides)



def changed(config: TrainConfig, **changes) -> TrainConfig:
    """``config`` with some fields or recipe options changed (options join the overrides)."""
    values = {f.name: getattr(config, f.name) for f in fields(config)}
    values["overrides"] = {**config.overrides}
    return train_config(**{**values, **changes})
