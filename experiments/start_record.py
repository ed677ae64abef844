"""Did the champion leave a start that walked more validation seeds? The start pair against
the champion, on validation and on the held-out seeds.

For each robust run folder, reads from its checkpoint the validation record of the start pair
(the run's first incumbent: the start genome of ``--start`` on both agents) and of the final
champion: seeds walked 120 s of M and the mean over the walks of both planes' RMS ZMP error
(cm). Beside them, from ``held_out_summary.csv``, the held-out walks of the champion and of
the linear law (3, 1) on the same seeds. Under the ``smooth`` champion rule a candidate
within one validation seed of the best record wins on tracking, so a champion may walk one
seed fewer than its start; ``--champion-floor start`` forbids that. ``floor_free`` says
whether that option would have changed nothing: the champion of every generation
(``generations.csv``) walks at least the start's seeds, so it stays eligible under the floor,
and the floor only removes candidates, so every generation, given the same incumbent,
chooses as this run did; by induction from the first generation (whose incumbent is the
start) such a run is, byte for byte, the run under the floor. The last lines pool the champion-minus-law held-out walks
of the runs whose champion walks fewer validation seeds than its start, and of the others.
Nothing is walked.

    python experiments/start_record.py results/balance/law-*
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from biped_marl.agents.agent_types import get_agent_type, start_genome
from biped_marl.env import AGENTS
from biped_marl.workers.training.run_folder import RunFolderError, load_run
from biped_marl.workers.training.validation import (ValidationWalk, pair_key, successes_of,
                                           tracking_error_m)


def record_figures(record: list | None, seeds: int) -> tuple[int | None, float | None]:
    """(seeds walked, mean tracking error in cm) of a full validation record, else Nones."""
    if record is None or len(record) != seeds:
        return None, None
    walks = [ValidationWalk.from_list(w) for w in record]
    return successes_of(record), 100 * tracking_error_m(walks)


def run_row(run: Path) -> dict | None:
    """The start and champion records and held-out walks of one robust run, or None."""
    config, state = load_run(run)
    summary_path = run / "held_out_summary.csv"
    if config.protocol != "robust" or state is None or not summary_path.exists():
        return None
    cache = state["memory"].get("validation", {})
    actor = get_agent_type(config.agent_type).actor
    start_walks, start_cm = None, None  # NN actors start at random weights: no start pair
    key = state["memory"].get("start_pair")  # kept by runs under --champion-floor start
    if key is None and actor in ("fuzzy", "linear"):
        key = pair_key({a: start_genome(actor, config.start) for a in AGENTS})
    if key is not None:
        start_walks, start_cm = record_figures(cache.get(key), config.validation_seeds)
    chosen = pd.read_csv(run / "generations.csv")["validation_successes"]
    floor_free = None if start_walks is None else bool((chosen >= start_walks).all())
    champ_walks, champ_cm = record_figures(cache.get(pair_key(state["champion"])),
                                           config.validation_seeds)
    summary = pd.read_csv(summary_path).set_index("controller")
    return {"run": run.name, "floor": config.champion_floor, "M": config.validation_seeds,
            "start_walks": start_walks, "start_cm": start_cm,
            "champion_walks": champ_walks, "champion_cm": champ_cm,
            "floor_free": floor_free,
            "held_out_champion": int(summary.loc["champion", "successes"]),
            "held_out_law": int(summary.loc["linear", "successes"])}


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="robust run folders")
    ns = p.parse_args(argv)
    try:
        rows = [r for r in map(run_row, ns.runs) if r is not None]
    except RunFolderError as error:
        raise SystemExit(str(error)) from None
    if not rows:
        raise SystemExit("no finished robust run folder among the arguments")
    table = pd.DataFrame(rows)
    for column in ("start_walks", "champion_walks"):
        table[column] = table[column].astype("Int64")  # a start the race dropped: <NA>
    table["held_out_gap"] = table["held_out_champion"] - table["held_out_law"]
    with pd.option_context("display.width", 200, "display.max_columns", None):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    known = table.dropna(subset=["start_walks", "champion_walks"])
    below = known["champion_walks"] < known["start_walks"]
    for label, part in (("below its start", known[below]), ("at or above it", known[~below])):
        if len(part):
            print(f"champion {label} on validation: {len(part)} runs, held-out walks minus "
                  f"the law's {part['held_out_gap'].sum():+d} in all "
                  f"({part['held_out_gap'].mean():+.2f} per run)")
    return table


if __name__ == "__main__":
    main()
