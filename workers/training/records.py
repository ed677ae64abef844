"""Reading what a run recorded: config.json and checkpoints of this version (a recipe and
its overrides) and of the versions before recipes existed (every field spelled out).

An older record is read as the recipe of its protocol that it differs from least, plus its
differences as overrides. Fields that later versions renamed, added or removed are mapped
here, so that every committed run reads as the recipe it computed with, bit for bit.
"""

from __future__ import annotations

from dataclasses import fields

from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.recipes import closest_recipe, option_names

RENAMED_FIELDS = {"agent": "agent_type", "fuzzy_start": "start"}
"""Older names of fields, as records written before the rename hold them."""
ADDED_FIELDS = {"fuzzy_surface": "free", "start": "table3", "champion_floor": "none",
                "champion_shrink": 1.0}
"""Options added after runs were recorded, at the value every earlier run computed with."""
REMOVED_FIELDS = {"window_push_scale": 1.0, "pairing": "coevolution", "common_seeds": True,
                  "success_trials": 1, "critics_learn_from_champion": True,
                  "frl_learning_rate": 0.01, "confirmation_seeds": 0}
"""Fields removed when recipes replaced them (CHANGELOG.md names the commit that still has
their alternatives), at the one value a record may hold: what every run read here used."""
ROBUST_FIXED = {"validation_top_k": 0, "partner": "best", "champion": "smooth"}
"""Robust options that became the protocol's one behaviour, at that behaviour's value."""
PAPER_IGNORED = ("validation_top_k", "partner", "ranking", "champion", "scenarios",
                 "validation_seeds", "window_push_interval_s", "critic_warmup_generations",
                 "fuzzy_surface", "start", "champion_floor", "champion_shrink")
"""Fields older paper-protocol records carry that the paper protocol never read."""


class RecordError(ValueError):
    """A record that this version cannot read as a recipe (it names the field and value)."""


def is_recipe_record(record: dict) -> bool:
    """Whether a config.json ``config`` holds a recipe (this version) or every field."""
    return "recipe" in record


def flat_fields(record: dict) -> dict:
    """An older record's fields under today's names, added fields filled, removed fields
    checked and dropped; RecordError naming a removed option at another value."""
    out = {**ADDED_FIELDS, **{RENAMED_FIELDS.get(k, k): v for k, v in record.items()}}
    protocol = out.get("protocol") or "robust"
    fixed = {**REMOVED_FIELDS, **(ROBUST_FIXED if protocol == "robust" else {})}
    for name, value in fixed.items():
        if name in out and out.pop(name) != value:
            raise RecordError(f"the record computed with {name} = {record.get(name)!r}, an "
                              f"option this version no longer has (only {value!r}); "
                              f"CHANGELOG.md names the commit that still runs it")
    if protocol == "paper":
        for name in PAPER_IGNORED:
            out.pop(name, None)
    return out


def config_from_record(record: dict) -> TrainConfig:
    """The TrainConfig a config.json ``config`` records, of this version or older."""
    known = {f.name for f in fields(TrainConfig)}
    if is_recipe_record(record):
        named = {RENAMED_FIELDS.get(k, k): v for k, v in record.items()}
        unknown = sorted(set(named) - known)
        if unknown:
            raise RecordError(f"the record has fields this version does not know: "
                              f"{', '.join(unknown)}")
        return TrainConfig(**named)
    flat = flat_fields(record)
    protocol = flat.pop("protocol", None) or "robust"
    names = set(option_names(protocol))
    options = {k: flat.pop(k) for k in list(flat) if k in names}
    recipe, overrides = closest_recipe(protocol, options)
    unknown = sorted(set(flat) - known)
    if unknown:
        raise RecordError(f"the record has fields this version does not know: "
                          f"{', '.join(unknown)}")
    return TrainConfig(**flat, recipe=recipe.key, overrides=overrides)


def resolved_fields(record: dict) -> dict:
    """What a record (a config.json ``config`` or a checkpoint's) computes with, as
    ``TrainConfig.result_affecting`` gives it: comparable across versions."""
    return config_from_record(record).result_affecting()
