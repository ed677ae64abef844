"""The balance-quality targets a robust run is held to, checked from what the run folder logs.

A run's champion is compared with the linear law (3, 1) on the run's own held-out seeds: walks
not worse by the exact McNemar test, chatter at or under a ceiling in each plane, RMS ZMP
tracking error at or under the law's in each plane (both pooled over every step, as in
``held_out_summary.csv``), and, where push grids were run (``benchmarks/push_recovery.py``),
J50 within a tolerance of the law's in every direction. Over a set of runs, the pooled walks
must reach the law's pooled walks minus a slack. Nothing is walked here: every figure is read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .run_folder import load_run
from .seeds import held_out_seeds
from .statistics import discordant, mcnemar_exact

PUSH_DIRECTIONS = ("forward", "backward", "left", "right")
"""The push directions of ``benchmarks/push_recovery.py``'s J50 table, in its order."""


@dataclass(frozen=True)
class Targets:
    """The thresholds of the balance-quality targets."""

    mcnemar_alpha: float = 0.05
    """Walks are 'not worse' than the law's when the McNemar p-value is at least this."""
    chatter_ceiling: float = 0.25
    """Largest share of control steps whose measured ZMP jumps > 4 cm, per plane."""
    j50_tolerance_ns: float = 0.25
    """How far below the law's J50 a champion's may lie in any direction (N·s)."""
    pooled_walks_slack: int = 3
    """How many fewer walks than the law's, pooled over the runs, are allowed."""


def law_rows(run: Path, name: str = "linear"):
    """A reference's walks on the run's held-out seeds, read from the run's reference cache
    (the newest ``reference_<name>_*.csv`` with exactly those seeds), as a DataFrame indexed
    by seed; None when the cache holds none. Files cached under other code count: the walks'
    seeds are what is matched, not the source fingerprint."""
    import pandas as pd

    config, _ = load_run(run)
    cache = Path(config.reference_cache) if config.reference_cache else run
    if not cache.is_absolute() and not cache.exists():
        cache = run / cache
    seeds = held_out_seeds(config.seed, config.held_out_seeds)
    found = [p for p in sorted(cache.glob(f"reference_{name}_*.csv"),
                               key=lambda p: p.stat().st_mtime)
             if [int(s) for s in pd.read_csv(p)["seed"]] == seeds]
    return pd.read_csv(found[-1]).set_index("seed") if found else None


def read_j50(folder: Path) -> dict[str, float] | None:
    """J50 per direction (N·s) from a push grid's ``push_recovery_j50.csv``; None when the
    grid was not run."""
    import pandas as pd

    path = Path(folder) / "push_recovery_j50.csv"
    if not path.exists():
        return None
    table = pd.read_csv(path).set_index("direction")["j50_ns"]
    missing = [d for d in PUSH_DIRECTIONS if d not in table.index]
    if missing:
        raise ValueError(f"{path}: expected J50 rows for {list(PUSH_DIRECTIONS)}, "
                         f"missing {missing}")
    return {d: float(table[d]) for d in PUSH_DIRECTIONS}


def score_run(run: Path, push: dict[str, float] | None, law_push: dict[str, float] | None,
              targets: Targets = Targets()) -> dict:
    """One run's figures and verdicts against the law on its seeds. ``push`` and
    ``law_push`` are J50 per direction (None: the push target is not judged)."""
    import pandas as pd

    run = Path(run)
    summary = pd.read_csv(run / "held_out_summary.csv").set_index("controller")
    champ, law = summary.loc["champion"], summary.loc["linear"]
    walks = pd.read_csv(run / "held_out.csv").set_index("seed")
    law_walks = law_rows(run)
    if law_walks is None or not law_walks.index.equals(walks.index):
        raise ValueError(f"{run}: its reference cache holds no linear-law walks on its "
                         f"held-out seeds")
    only_champ, only_law = discordant(walks["success"].tolist(), law_walks["success"].tolist())
    p = mcnemar_exact(only_law, only_champ)
    worse = only_law > only_champ and p < targets.mcnemar_alpha
    row = {"run": run.name, "walks": int(champ["successes"]), "law_walks": int(law["successes"]),
           "only_champion": only_champ, "only_law": only_law, "mcnemar_p": p,
           "walks_ok": not worse}
    for plane in ("x", "y"):
        row[f"chatter_{plane}"] = float(champ[f"chatter_{plane}_share"])
        row[f"rms_{plane}_m"] = float(champ[f"zmp_rms_{plane}_m"])
        row[f"law_rms_{plane}_m"] = float(law[f"zmp_rms_{plane}_m"])
    row["chatter_ok"] = all(row[f"chatter_{p_}"] <= targets.chatter_ceiling for p_ in "xy")
    row["rms_ok"] = all(row[f"rms_{p_}_m"] <= row[f"law_rms_{p_}_m"] for p_ in "xy")
    judged = push is not None and law_push is not None
    for d in PUSH_DIRECTIONS:
        row[f"j50_{d}_ns"] = push[d] if push else float("nan")
        row[f"law_j50_{d}_ns"] = law_push[d] if law_push else float("nan")
    row["j50_ok"] = (all(push[d] >= law_push[d] - targets.j50_tolerance_ns
                         for d in PUSH_DIRECTIONS) if judged else None)
    verdicts = [row["walks_ok"], row["chatter_ok"], row["rms_ok"], row["j50_ok"]]
    row["all_ok"] = None if None in verdicts else all(verdicts)
    return row


def pooled_walks(rows: list[dict], targets: Targets = Targets()) -> dict:
    """The pooled walks target over a set of scored runs."""
    walks = sum(r["walks"] for r in rows)
    law = sum(r["law_walks"] for r in rows)
    return {"walks": walks, "law_walks": law,
            "pooled_ok": walks >= law - targets.pooled_walks_slack}


def score_runs(runs: list[Path], push_root: Path, law_push: Path,
               targets: Targets = Targets()) -> tuple[list[dict], dict]:
    """Score each run (its push grid is ``push_root/<run name>``) and the pooled walks."""
    law_j50 = read_j50(law_push)
    rows = [score_run(run, read_j50(Path(push_root) / Path(run).name), law_j50, targets)
            for run in runs]
    return rows, pooled_walks(rows, targets)
