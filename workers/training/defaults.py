"""Where a TrainConfig field left as None, or missing from a saved config, takes its value:
the protocols' defaults, the defaults that depend on the agent type, and the values that runs
recorded before a field existed computed with."""

from __future__ import annotations

from biped_marl.agents.paper import MUTATION_PROBABILITY, MUTATION_RANGE, POPULATION

PROTOCOL_DEFAULTS = {
    "paper": {"population": POPULATION, "window_s": 6.0, "init_noise": 0.1,
              "mutation_range": MUTATION_RANGE, "mutation_probability": MUTATION_PROBABILITY,
              "window_push_interval_s": 0.0, "window_push_scale": 1.0,
              "validation_top_k": 1, "partner": "champion", "ranking": "survival",
              "champion": "validated", "stop_on_success": True},
    "robust": {"population": 20, "window_s": 8.0, "init_noise": 3.0, "mutation_range": 3.0,
               "mutation_probability": 0.8, "window_push_interval_s": 2.0,
               "window_push_scale": 1.0, "validation_top_k": 0, "partner": "best",
               "ranking": "graded-tracking", "champion": "smooth", "stop_on_success": False},
}
"""Per-protocol defaults of the options left as None. ``paper`` is §5.1 (population 100,
mutation probability 0.1 at one site, U(−1, 1) gene-scale steps) with the near-clone start
of the first build; ``robust`` gives the search the reach to move the expert's gains
(about 6.6°/unit) to gains like (3, 1) within the budget, with longer windows than paper
(docs/experiments/learning.md)."""
LAW_START_OPTIONS = {"ranking": "graded-margin-capped", "start": "law",
                     "fuzzy_surface": "odd", "champion_floor": "start",
                     "champion_shrink": 0.25}
"""The option set of the "started at the answer" baseline (``law_start_options()``): the
search starts at the law (3, 1) on a mirrored surface, ranks by the capped frontal margin,
keeps no champion that walks fewer validation seeds than that start, and returns a quarter
of the champion's departure from it. It was the robust default of gafrl-a, gafrl-b and
gafrl-c from a8d98bf to the commit that made the paper's expert start the default again
(CHANGELOG.md); a run recorded under it records every one of these fields."""
BASE_DEFAULTS = {"start": "table3", "fuzzy_surface": "free", "champion_floor": "none",
                 "champion_shrink": 1.0}
"""The values of these fields for every agent type and protocol: the search starts where the
paper starts (Table 3's rules, or random weights for garl), on the paper's free surface, and
returns its champion as found."""
RENAMED_FIELDS = {"agent": "agent_type", "fuzzy_start": "start"}
"""Older names of TrainConfig fields, as config.json and checkpoints written before the
rename hold them (``current_fields`` reads them under the current names)."""
ADDED_FIELDS = {"fuzzy_surface": "free", "start": "table3", "champion_floor": "none",
                "confirmation_seeds": 0, "champion_shrink": 1.0}
"""TrainConfig fields added after runs were recorded, with the value that every run recorded
before them computed with (``current_fields`` reads a missing one as that value)."""


def type_defaults(protocol: str, agent_type) -> dict:
    """The defaults that depend on the agent type as well as the protocol (before
    ``PROTOCOL_DEFAULTS``): ``BASE_DEFAULTS`` for every type and protocol."""
    del protocol, agent_type
    return BASE_DEFAULTS


def law_start_options() -> list[str]:
    """The gafrl-train options of the "started at the answer" baseline
    (``LAW_START_OPTIONS``)."""
    return [item for name, value in LAW_START_OPTIONS.items()
            for item in ("--" + name.replace("_", "-"), str(value))]


def current_fields(record: dict) -> dict:
    """A saved config's fields under their current names (``RENAMED_FIELDS``), with the
    fields added since it was recorded at the values it computed with (``ADDED_FIELDS``)."""
    return {**ADDED_FIELDS, **{RENAMED_FIELDS.get(k, k): v for k, v in record.items()}}
