"""Did two runs search alike? Their champions' actors and critics, and their per-generation
logs, compared field by field.

Two agent types that differ only in the critic and its feedback (gafrl-b: TD critic, crisp
feedback; gafrl-c: fuzzy critic, fuzzy feedback) search the same actors whenever the
critic's value never changes the order of a tournament pair. This prints, for each agent,
whether the champions' actor parameters are equal bit for bit (else the largest absolute
difference), the same for the critics, the policies' other fields that differ, and the
first generation from which each column of ``generations.csv`` differs between the runs.

    python experiments/same_search.py results/balance/law-odd-capped-gafrl-b-seed0 \\
        results/balance/law-odd-capped-gafrl-c-seed0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.env import AGENTS


def load_json(run: Path, name: str) -> dict:
    """The run folder's ``name`` (JSON), refused by name when it is missing."""
    path = run / name
    if not path.is_file():
        raise SystemExit(f"{run}: no {name}; expected a finished run folder")
    return json.loads(path.read_text())


def compare_arrays(first, second) -> str:
    """'equal' when every number matches bit for bit, else the largest absolute difference."""
    a, b = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if a.shape != b.shape:
        return f"shapes differ {a.shape} against {b.shape}"
    if np.array_equal(a, b):
        return "equal"
    return f"differ, largest |difference| {np.max(np.abs(a - b)):.3g}"


def flat_numbers(tree) -> list[float]:
    """Every number of a nested dict/list, in key order (the parameters of an actor/critic)."""
    if isinstance(tree, dict):
        return [x for key in sorted(tree) for x in flat_numbers(tree[key])]
    if isinstance(tree, list):
        return [x for item in tree for x in flat_numbers(item)]
    if isinstance(tree, (int, float)) and not isinstance(tree, bool):
        return [float(tree)]
    return []


def first_differing_generation(first: pd.DataFrame, second: pd.DataFrame) -> dict[str, int]:
    """For each column both logs have, the first generation whose values differ."""
    rows = min(len(first), len(second))
    out = {}
    for column in first.columns:
        if column == "generation" or column not in second.columns:
            continue
        a, b = first[column].iloc[:rows], second[column].iloc[:rows]
        differs = ~((a == b) | (a.isna() & b.isna()))
        if differs.any():
            out[column] = int(first["generation"].iloc[int(np.argmax(differs.to_numpy()))])
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first", type=Path, help="a finished run folder")
    parser.add_argument("second", type=Path, help="another finished run folder")
    args = parser.parse_args(argv)
    policies = [load_json(run, "policy.json") for run in (args.first, args.second)]
    print(f"{args.first.name} ({policies[0]['agent']}) against "
          f"{args.second.name} ({policies[1]['agent']})")
    for agent in AGENTS:
        for part, label in (("agents", "actor"), ("critics", "critic")):
            trees = [p.get(part, {}).get(agent) for p in policies]
            print(f"  {agent} {label}: "
                  f"{compare_arrays(flat_numbers(trees[0]), flat_numbers(trees[1]))}")
    other = sorted(key for key in set(policies[0]) | set(policies[1])
                   if key not in ("agents", "critics")
                   and policies[0].get(key) != policies[1].get(key))
    print(f"  other policy fields that differ: {', '.join(other) or 'none'}")
    for run in (args.first, args.second):
        if not (run / "generations.csv").is_file():
            raise SystemExit(f"{run}: no generations.csv; expected a finished run folder")
    logs = [pd.read_csv(run / "generations.csv") for run in (args.first, args.second)]
    differing = first_differing_generation(*logs)
    print(f"  generations.csv: {min(len(logs[0]), len(logs[1]))} generations in common")
    for column, generation in differing.items():
        print(f"    {column}: differs from generation {generation}")
    if not differing:
        print("    every common column equal")


if __name__ == "__main__":
    main()
