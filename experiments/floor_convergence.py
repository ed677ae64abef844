"""Is a run under ``--champion-floor start`` the run without the floor, from some generation on?

The floor changes only the choice of the champion: under the robust protocol the critics
learn from the population's windows and (``--partner best``) each genome walks beside the
other agent's previous best pair, so the search is the same with or without it. Two runs of
the same options but the floor differ only while their champions differ. Given a floor run,
finished or stopped at its checkpoint after generation g, and the finished run without the
floor, this checks, from the two folders alone:

1. the same search: the search columns of ``generations.csv`` (fitness, windows survived,
   simulated seconds, candidates walked, and the success flag) are equal over the floor run's generations, and
   its validation cache is the other run's first entries, key for key and walk for walk;
2. the same champion after generation g: the two runs log the same champion record for
   generation g (the ``validation_*`` columns: successes, walk time, chatter and RMS error
   per plane, each a mean over 16 walks), and the floor run's checkpointed champion is a
   pair of the other run's cache;
3. nothing the floor would refuse later: every champion of the other run after generation g
   walks at least the start pair's validation seeds (``start_record.py``'s ``floor_free``
   from g on). The floor only removes candidates below that, so every later generation,
   given the same incumbent, chooses as the run without it did.

When all three hold, the floor run, carried on, is the other run: its final champion, held-out
walks and push grid are that run's. Nothing is walked.

    python experiments/floor_convergence.py FLOOR_RUN RUN
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.training.robust_protocol import VALIDATION_FIGURES
from biped_marl.workers.training.run_folder import RunFolderError, load_run
from biped_marl.workers.training.validation import pair_key, successes_of

SEARCH_COLUMNS = ("best_fitness_x", "best_fitness_y", "mean_fitness_x", "mean_fitness_y",
                  "mean_survived_x", "mean_survived_y", "best_survived_x", "best_survived_y",
                  "sim_seconds_total", "candidates_walked", "success")
"""generations.csv columns that the search alone sets, and the success flag (the summary's
first success: it must be the same generation's in both for the summaries to agree)."""
CHAMPION_COLUMNS = ("validation_successes", "validation_walk_time_s",
                    *(f"validation_{f}" for f in VALIDATION_FIGURES))
"""generations.csv columns of the generation's champion record."""
IGNORED_FIELDS = frozenset({"out", "workers", "address", "reference_cache", "champion_floor"})
"""Config fields in which the two runs may differ."""


def load_pair(floor_run: Path, run: Path) -> tuple:
    """(config, floor state, state, floor rows, rows), or SystemExit naming what does not fit."""
    try:
        floor_config, floor_state = load_run(floor_run, need_state=True)
        config, state = load_run(run, need_state=True)
    except RunFolderError as error:
        raise SystemExit(str(error)) from None
    if floor_config.champion_floor != "start" or config.champion_floor != "none":
        raise SystemExit(f"expected a run under --champion-floor start ({floor_run}: "
                         f"{floor_config.champion_floor!r}) and one without it ({run}: "
                         f"{config.champion_floor!r})")
    mine, other = floor_config.to_dict(), config.to_dict()
    differ = sorted(k for k in mine if k not in IGNORED_FIELDS and mine[k] != other.get(k))
    if differ:
        raise SystemExit(f"{floor_run} and {run} were not trained alike: they differ in "
                         f"{', '.join(differ)}")
    rows = pd.read_csv(run / "generations.csv")
    floor_rows = pd.read_csv(floor_run / "generations.csv").iloc[:floor_state["generation"]]
    return config, floor_state, state, floor_rows, rows


def same_values(a: pd.Series, b: pd.Series) -> bool:
    """Equal as float64 values, whatever dtype the CSV reader gave each (a column of 1s in a
    few rows reads as int, the same column of a longer run as float)."""
    return np.array_equal(a.to_numpy(dtype=float), b.to_numpy(dtype=float), equal_nan=True)


def check(floor_run: Path, run: Path) -> dict:
    """The three conditions of the module doc, each True or False, and the figures used."""
    config, floor_state, state, floor_rows, rows = load_pair(floor_run, run)
    g = len(floor_rows)
    search = all(same_values(floor_rows[c], rows[c].iloc[:g]) for c in SEARCH_COLUMNS)
    floor_cache = list(floor_state["memory"]["validation"].items())
    cache = list(state["memory"]["validation"].items())
    same_cache = cache[:len(floor_cache)] == floor_cache
    columns = list(CHAMPION_COLUMNS)
    same_champion = (same_values(floor_rows[columns].iloc[g - 1], rows[columns].iloc[g - 1])
                     and pair_key(floor_state["champion"]) in state["memory"]["validation"])
    start = successes_of(floor_state["memory"]["validation"][floor_state["memory"]["start_pair"]],
                         config.champion)
    later = rows["validation_successes"].iloc[g:]
    return {"generation": g, "generations_without": len(rows), "search": search,
            "cache": same_cache, "champion": same_champion, "start_walks": start,
            "later_lowest": int(later.min()) if len(later) else None,
            "later_ok": bool((later >= start).all())}


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("floor_run", type=Path, help="run folder under --champion-floor start")
    p.add_argument("run", type=Path, help="the finished run without the floor")
    ns = p.parse_args(argv)
    verdict = check(ns.floor_run, ns.run)
    g = verdict["generation"]
    print(f"floor run checkpointed after generation {g} of the other run's "
          f"{verdict['generations_without']}")
    print(f"1. same search over generations 1-{g}: {verdict['search']}; its validation "
          f"cache is the other run's first entries: {verdict['cache']}")
    print(f"2. same champion record after generation {g}: {verdict['champion']}")
    lowest = verdict["later_lowest"]
    print(f"3. the other run's later champions walk at least the start's "
          f"{verdict['start_walks']} validation seeds: {verdict['later_ok']} "
          + ("(no later generation)" if lowest is None else f"(lowest {lowest})"))
    verdict["converged"] = all(verdict[k] for k in ("search", "cache", "champion", "later_ok"))
    print(f"the floor run is the other run from generation {g} on: {verdict['converged']}")
    return verdict


if __name__ == "__main__":
    main()
