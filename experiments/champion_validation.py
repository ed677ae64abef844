"""A robust run's champion, generation by generation, on its validation seeds.

Prints for each generation the champion's source, its validation walks (of M) and the mean of
its walks' RMS ZMP error and chatter per plane. Rows written since the ``validation_*``
columns exist (``workers.training.robust_protocol``) are read from ``generations.csv``; older rows are
reconstructed from the checkpoint's validation cache, whose records are in the order the
candidates were first walked (each generation adds ``candidates_walked`` of them, the last
being the generation's best pair); a champion from ``--validation-top-k`` candidates is not
reconstructed (NaN). Under ``--champion sturdy`` it also prints the push score of each
generation's champion and, for the final champion, the pushes survived per direction
(``workers.training.push_validation``); under ``--ranking graded-pushes``, the push grades of the
top genome and the population mean per plane (``workers.training.push_grade``).

    python experiments/champion_validation.py results/balance/tracking-gafrl-c-seed0
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from biped_marl.workers.training.robust_protocol import VALIDATION_FIGURES as FIGURES
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.training.push_validation import (PUSH_PHASES, PUSH_VALIDATION_SEEDS,
                                               direction_survivals)
from biped_marl.workers.training.validation import ValidationWalk, pair_key


def champion_rows(run: Path) -> pd.DataFrame:
    """One row per generation: source, validation successes and the four figures."""
    _, state = load_run(run, need_state=True)
    records = list(state["memory"]["validation"].values())
    table = pd.read_csv(run / "generations.csv")
    rows, position, champion = [], 0, None
    for _, row in table.iterrows():
        fresh = records[position:position + int(row["candidates_walked"])]
        position += int(row["candidates_walked"])
        source = row["champion_source"]
        if source == "both" and fresh:
            champion = fresh[-1]  # the generation's best pair is its last candidate
        elif source == "incumbent" and champion is None:
            champion = fresh[0]  # the first generation walks the incumbent first
        elif source not in ("both", "incumbent"):
            champion = None  # a top-k candidate: not reconstructed
        logged = all(f"validation_{f}" in row and not math.isnan(row[f"validation_{f}"])
                     for f in FIGURES)
        walks = [ValidationWalk.from_list(w) for w in champion or []]
        figures = {f: (row[f"validation_{f}"] if logged else
                       sum(getattr(w, f) for w in walks) / len(walks) if walks else math.nan)
                   for f in FIGURES}
        rows.append({"generation": int(row["generation"]),
                     "sim_s": round(float(row["sim_seconds_total"])),
                     "source": row["champion_source"],
                     "walks": int(row["validation_successes"]), "success": bool(row["success"]),
                     "rms_x_cm": 100 * figures["zmp_rms_x_m"],
                     "rms_y_cm": 100 * figures["zmp_rms_y_m"],
                     "chatter_x": figures["chatter_x_share"],
                     "chatter_y": figures["chatter_y_share"],
                     "from": "generations.csv" if logged else "checkpoint",
                     **({"push": int(row["validation_push_score"])}
                        if not math.isnan(row.get("validation_push_score", math.nan)) else {}),
                     **_grades(row)})
    return pd.DataFrame(rows)


def _grades(row: pd.Series) -> dict:
    """The generation's push grades per plane, top genome and population mean (``graded-pushes``
    ranking only; ``workers.training.push_grade``)."""
    out = {}
    for plane in ("x", "y"):
        for which in ("best", "mean"):
            value = row.get(f"{which}_push_grade_{plane}", math.nan)
            if not math.isnan(value):
                out[f"{which}_grade_{plane}"] = value
    return out


def final_pushes(run: Path) -> dict | None:
    """The final champion's pushes survived per direction (None without push validation)."""
    _, state = load_run(run, need_state=True)
    pushes = state["memory"].get("push_validation")
    if not pushes:
        return None
    record = pushes.get(pair_key(state["champion"]))
    return None if record is None else direction_survivals(record)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a robust run folder with its checkpoint")
    ns = p.parse_args(argv)
    table = champion_rows(ns.run)
    print(table.round(3).to_string(index=False))
    survived = final_pushes(ns.run)
    if survived is not None:
        per = PUSH_VALIDATION_SEEDS * PUSH_PHASES
        print("final champion, pushes survived: "
              + ", ".join(f"{name} {n} of {per}" for name, n in survived.items()))
    return table


if __name__ == "__main__":
    main()
