"""Which key of the ranking decided the GA's tournaments: the share of genome pairs each key
field decided, per agent, averaged over a run's generations.

A robust run logs, per generation and agent, the share of its population's genome pairs
whose order each field of the ranking key decided, the first field in which their keys
differ (``decided_by_<field>_<plane>`` in ``generations.csv``; ``ranking.deciding_shares``).
A binary tournament between two distinct genomes drawn at random is decided by a field with
that probability. This prints the mean share over the generations (and over those from
``--from-generation`` on, e.g. after the critic's warm-up, when the critic's value can
decide), per run and agent, so "the margin grade separated genomes" or "the critic only
breaks ties" is a number.

    python experiments/deciding_keys.py results/balance/law-odd-capped-gafrl-a-seed1

Runs trained before the columns existed have none and are refused by name.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.quality import PLANES
from biped_marl.workers.training.ranking import RANKINGS
from biped_marl.workers.training.run_folder import load_run

PREFIX = "decided_by_"
"""The generations.csv column prefix of the deciding shares."""


def deciding_table(run: Path, from_generation: int = 1) -> pd.DataFrame:
    """Rows (plane, key field, in the ranking's order): the mean share of genome pairs the
    field decided over the run's generations from ``from_generation`` on."""
    path = Path(run) / "generations.csv"
    if not path.is_file():
        raise SystemExit(f"{run}: no generations.csv (expected a run folder)")
    config, _ = load_run(run)
    if config.protocol != "robust":
        raise SystemExit(f"{run}: a {config.protocol!r} run; only robust runs rank by keys")
    rows = pd.read_csv(path)
    rows = rows[rows["generation"] >= from_generation]
    if rows.empty:
        raise SystemExit(f"{run}: no generation from {from_generation} on")
    table = []
    for plane in PLANES:
        for field in (*RANKINGS[config.ranking], "tie"):
            column = f"{PREFIX}{field}_{plane}"
            if column in rows and rows[column].notna().any():
                table.append({"plane": plane, "field": field, "share": rows[column].mean(),
                              "generations": int(rows[column].notna().sum())})
    if not table:
        raise SystemExit(f"{run}: generations.csv has no {PREFIX}* columns (trained before "
                         f"the deciding shares were logged)")
    return pd.DataFrame(table)


def main(argv: list[str] | None = None) -> dict[str, pd.DataFrame]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="robust run folders")
    p.add_argument("--from-generation", type=int, default=1,
                   help="average over the generations from this one on (default 1: all)")
    ns = p.parse_args(argv)
    if ns.from_generation < 1:
        raise SystemExit(f"--from-generation must be 1 or more, got {ns.from_generation}")
    tables = {}
    for run in ns.runs:
        table = deciding_table(run, ns.from_generation)
        tables[str(run)] = table
        wide = table.pivot(index="field", columns="plane", values="share")
        wide = wide.loc[list(dict.fromkeys(table["field"]))]
        print(f"{run}: share of genome pairs decided, generations {ns.from_generation}+ "
              f"({table['generations'].max()} generations)")
        print(wide.rename(columns=dict(zip(PLANES, AGENTS)))
              .to_string(float_format=lambda v: f"{v:.3f}"))
    return tables


if __name__ == "__main__":
    main()
