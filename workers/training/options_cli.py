"""How a TrainConfig reads as a ``gafrl-train`` command line, and back: option names, the
boolean flags, and the older spellings that recorded commands still use."""

from __future__ import annotations

from dataclasses import fields

OPTION_NAMES = {"agent_type": "--agent"}
"""Fields whose option is not ``--field-name``."""
OPTION_ALIASES = {"start": ("--fuzzy-start",)}
"""Older options of renamed fields, still parsed, so that recorded commands run as written."""
STOP_FLAG, KEEP_GOING_FLAG = "--stop-on-success", "--keep-going"
"""The flags that set the option ``stop_on_success`` to true and to false."""


def option_name(field_name: str) -> str:
    """The ``gafrl-train`` option of a TrainConfig field or recipe option."""
    return OPTION_NAMES.get(field_name, "--" + field_name.replace("_", "-"))


def command_line(config) -> list[str]:
    """The ``gafrl-train`` command of ``config``: agent, seed, recipe and out always, then
    every other field not at its default and every override."""
    argv = ["gafrl-train"]
    for f in fields(config):
        value = getattr(config, f.name)
        if f.name == "overrides":
            continue
        if f.name in ("agent_type", "seed", "recipe", "out") or value != f.default:
            argv += [option_name(f.name), str(value)]
    for name, value in config.overrides.items():
        if name == "stop_on_success":
            argv.append(STOP_FLAG if value else KEEP_GOING_FLAG)
        else:
            argv += [option_name(name), str(value)]
    return argv
