"""The balance ablation: what each choice of the robust protocol does to how the champion
balances, run seed by run seed, against the first row and the linear law (3, 1).

Each row is the first row (``DEFAULT``: gafrl-c under the robust default,
``--max-sim-seconds 56000``) with the gafrl-train
options of ``ROWS`` changed, on each run seed of ``--seeds``; its run folder is
``<root>/<folder>`` with the seed filled in. A folder trained under other options than its row
states is refused by name (the table cannot mislabel a run), and a missing one is listed as
not run, or trained with ``--train`` (resumed when checkpointed; about 30 min on 2 workers).

Per run it prints the held-out walks against the law's (McNemar), the balance-quality
figures (chatter, RMS ZMP error, Sm per plane, as ``held_out_summary.csv`` pools them), J50
per direction from the run's push grid (``<push-root>/<folder>``, else ``-``), the targets
met (``workers.reporting.balance_targets``), the training's simulated seconds and generations, and
then, for every row but the first, the paired difference from the first row's champion on
the same 50 seeds (the per-walk figures, mean with a bootstrap 95 % interval; ``*`` where
it excludes 0), and per row the pooled walks and the runs that met each target. The per-run
table goes to ``--out`` as CSV.

    python experiments/balance_ablation.py                  # seeds 0-2, read only
    python experiments/balance_ablation.py --seeds 0 --train --workers 2
"""

from __future__ import annotations

import argparse
import json
import shlex
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.reporting.balance_targets import PUSH_DIRECTIONS, read_j50, score_run
from biped_marl.workers.evaluation.statistics import bootstrap_mean_interval

DEFAULT = ("--agent", "gafrl-c", "--max-sim-seconds", "56000")
"""The first row's gafrl-train options (besides seed, out and where it runs): the robust
protocol's default for gafrl-c, which every other row changes."""
ROWS: dict[str, tuple[str, tuple[str, ...]]] = {
    "the default (graded-tracking, Table 3 start)": ("tracking-gafrl-c-seed{seed}", ()),
    "no critic (its key held at 0)": ("nocritic-gafrl-c-seed{seed}",
                                      ("--critic-warmup-generations", "100")),
    "odd fuzzy surface (no offset)": ("odd-gafrl-c-seed{seed}", ("--fuzzy-surface", "odd")),
    "search started at the law (3, 1)": ("law-gafrl-c-seed{seed}", ("--start", "law")),
    "started at the law, odd surface": ("law-odd-gafrl-c-seed{seed}",
                                        ("--start", "law", "--fuzzy-surface", "odd")),
    "law start, odd surface, gafrl-a": ("law-odd-gafrl-a-seed{seed}",
                                        ("--agent", "gafrl-a", "--start", "law",
                                         "--fuzzy-surface", "odd")),
    "law start, odd surface, gafrl-b": ("law-odd-gafrl-b-seed{seed}",
                                        ("--agent", "gafrl-b", "--start", "law",
                                         "--fuzzy-surface", "odd")),
    "law start, odd surface, start floor": ("law-odd-floor-gafrl-c-seed{seed}",
                                            ("--start", "law", "--fuzzy-surface", "odd",
                                             "--champion-floor", "start")),
    "law start, odd surface, start floor, gafrl-b": ("law-odd-floor-gafrl-b-seed{seed}",
                                                     ("--agent", "gafrl-b", "--start", "law",
                                                      "--fuzzy-surface", "odd",
                                                      "--champion-floor", "start")),
    "law start, odd surface, start floor, gafrl-a": ("law-odd-floor-gafrl-a-seed{seed}",
                                                     ("--agent", "gafrl-a", "--start", "law",
                                                      "--fuzzy-surface", "odd",
                                                      "--champion-floor", "start")),
    "law start, odd surface, start floor, confirmed, gafrl-b": (
        "law-odd-confirm-gafrl-b-seed{seed}",
        ("--agent", "gafrl-b", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--confirmation-seeds", "16")),
    "law start, odd surface, start floor, confirmed, gafrl-c": (
        "law-odd-confirm-gafrl-c-seed{seed}",
        ("--start", "law", "--fuzzy-surface", "odd", "--champion-floor", "start",
         "--confirmation-seeds", "16")),
    "law start, odd surface, start floor, confirmed, gafrl-a": (
        "law-odd-confirm-gafrl-a-seed{seed}",
        ("--agent", "gafrl-a", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--confirmation-seeds", "16")),
    "law start, odd surface, start floor, margin ranking, gafrl-b": (
        "law-odd-margin-gafrl-b-seed{seed}",
        ("--agent", "gafrl-b", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--ranking", "graded-margin")),
    "law start, odd surface, start floor, capped margin ranking, gafrl-b": (
        "law-odd-capped-gafrl-b-seed{seed}",
        ("--agent", "gafrl-b", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--ranking", "graded-margin-capped")),
    "law start, odd surface, start floor, capped margin ranking, gafrl-a": (
        "law-odd-capped-gafrl-a-seed{seed}",
        ("--agent", "gafrl-a", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--ranking", "graded-margin-capped")),
    "law start, odd surface, start floor, capped margin ranking, gafrl-c": (
        "law-odd-capped-gafrl-c-seed{seed}",
        ("--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--ranking", "graded-margin-capped")),
    "law start, odd surface, start floor, sufficient champion, gafrl-a": (
        "law-odd-sufficient-gafrl-a-seed{seed}",
        ("--agent", "gafrl-a", "--start", "law", "--fuzzy-surface", "odd",
         "--champion-floor", "start", "--champion", "sufficient")),
    "crisp feedback (gafrl-b)": ("tracking-gafrl-b-seed{seed}", ("--agent", "gafrl-b")),
    "AHC critic, crisp feedback (gafrl-a)": ("tracking-gafrl-a-seed{seed}",
                                             ("--agent", "gafrl-a")),
    "NN actor from random weights (garl)": ("tracking-garl-seed{seed}", ("--agent", "garl")),
    "linear law, same search (ga-linear)": ("tracking-ga-linear-seed{seed}",
                                            ("--agent", "ga-linear")),
    "ga-linear started at the law (3, 1)": ("law-ga-linear-seed{seed}",
                                            ("--agent", "ga-linear", "--start", "law")),
    "the law-start baseline without the critic (its key held at 0)": (
        "default-nocritic-gafrl-c-seed{seed}",
        ("--start", "law", "--fuzzy-surface", "odd", "--champion-floor", "start", "--ranking",
         "graded-margin-capped", "--champion-shrink", "0.25", "--critic-warmup-generations",
         "100")),
    "sturdy champion": ("sturdy-gafrl-c-seed{seed}", ("--champion", "sturdy")),
    "push grade in the ranking": ("pushes-gafrl-c-seed{seed}",
                                  ("--ranking", "graded-pushes", "--max-sim-seconds", "54500")),
}
"""Row label: (run folder with ``{seed}``, options changed against DEFAULT)."""
WHERE_FIELDS = frozenset({"out", "workers", "address", "reference_cache", "trace_digits",
                          "max_generations"})
"""Config fields that say where a run ran, not what it computed (a row may differ in them)."""
FIGURES = ("chatter_x_share", "chatter_y_share", "zmp_rms_x_m", "zmp_rms_y_m")
"""The per-walk figures whose paired difference from the default is printed."""
INTEGER_COLUMNS = ("walks", "law_walks", "sim_s", "generations")
"""Columns of counts (blank for a row not run)."""
BOOTSTRAP_SEED = 20261218
"""Seed of the bootstrap's generators (an instrument's own stream; one per row and run seed,
so a row's intervals do not depend on which other rows are listed)."""


def expected_config(options: tuple[str, ...], seed: int, folder: Path):
    """The TrainConfig a row's options give for one run seed and folder."""
    from biped_marl.workers.cli import parse_train_args

    argv = [*DEFAULT, *options, "--seed", str(seed), "--out", str(folder)]
    return parse_train_args(argv)[0]


def check_folder(label: str, options: tuple[str, ...], seed: int, folder: Path) -> None:
    """ValueError naming the folder and the fields where it was not trained as its row says."""
    from biped_marl.workers.training.run_folder import load_run

    want = expected_config(options, seed, folder).to_dict()
    have = load_run(folder)[0].to_dict()
    wrong = {k: (have.get(k), want[k]) for k in want
             if k not in WHERE_FIELDS and have.get(k) != want[k]}
    if wrong:
        text = ", ".join(f"{k}={h!r} (row: {w!r})" for k, (h, w) in sorted(wrong.items()))
        raise ValueError(f"{folder} is not the row {label!r} "
                         f"(options {shlex.join(options) or 'none'}): {text}")


def train(options: tuple[str, ...], seed: int, folder: Path, workers: int, cache: Path) -> None:
    """Train (or resume) one row's run through the reproduction's runner."""
    from biped_marl.workers.cli import parse_train_args
    from biped_marl.workers.reporting.reproduce import train_or_read

    argv = [*DEFAULT, *options, "--seed", str(seed), "--out", str(folder), "--quiet",
            "--workers", str(workers), "--reference-cache", str(cache)]
    train_or_read(parse_train_args(argv)[0], progress=True)


def run_row(label: str, seed: int, folder: Path, push_root: Path, law_j50) -> dict:
    """One finished run's figures and verdicts."""
    scored = score_run(folder, read_j50(push_root / folder.name), law_j50)
    summary = json.loads((folder / "summary.json").read_text())
    quality = pd.read_csv(folder / "held_out_summary.csv").set_index("controller")
    row = {"row": label, "seed": seed, "run": folder.name,
           "walks": scored["walks"], "law_walks": scored["law_walks"],
           "mcnemar_p": round(scored["mcnemar_p"], 3)}
    for plane in "xy":
        row[f"chatter_{plane}"] = round(scored[f"chatter_{plane}"], 3)
        row[f"rms_{plane}_cm"] = round(100 * scored[f"rms_{plane}_m"], 2)
        row[f"law_rms_{plane}_cm"] = round(100 * scored[f"law_rms_{plane}_m"], 2)
        row[f"sm_{plane}_hz"] = round(float(quality.loc["champion", f"smoothness_{plane}_hz"]), 2)
    for d in PUSH_DIRECTIONS:
        row[f"j50_{d}_ns"] = round(scored[f"j50_{d}_ns"], 2)
    met = [k for k in ("walks", "chatter", "rms", "j50") if scored[f"{k}_ok"]]
    row["met"] = ", ".join(met) if met else "none"
    row["sim_s"] = round(summary["sim_seconds_total"])
    row["generations"] = summary["iterations"]
    return row


def paired(folder: Path, default: Path, rng: np.random.Generator) -> dict:
    """The per-walk figures of a run's champion minus the default's, on the same seeds."""
    mine = pd.read_csv(folder / "held_out.csv").set_index("seed")
    base = pd.read_csv(default / "held_out.csv").set_index("seed")
    if not mine.index.equals(base.index):
        raise ValueError(f"{folder} and {default} have different held-out seeds")
    out = {}
    for figure in FIGURES:
        scale = 100.0 if figure.endswith("_m") else 1.0
        mean, low, high = bootstrap_mean_interval(scale * (mine[figure] - base[figure]), rng)
        mark = "*" if low > 0 or high < 0 else ""
        out[figure.removesuffix("_share").replace("_m", "_cm")] = \
            f"{mean:+.3f} [{low:+.3f}, {high:+.3f}]{mark}"
    return out


def pooled(table: pd.DataFrame) -> pd.DataFrame:
    """Per row over its finished runs: the pooled walks against the law's and on how many
    runs each target was met."""
    done = table[table["met"] != "not run"]
    out = []
    for label, runs in done.groupby("row", sort=False):
        line = {"row": label, "runs": len(runs),
                "walks (law)": f"{runs['walks'].sum()} ({runs['law_walks'].sum()})"}
        for target in ("walks", "chatter", "rms", "j50"):
            hits = sum(target in m.split(", ") for m in runs["met"])
            line[target] = f"{hits}/{len(runs)}"
        out.append(line)
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="run seeds")
    p.add_argument("--root", type=Path, default=Path("results/balance"),
                   help="folder of the rows' run folders")
    p.add_argument("--push-root", type=Path, default=Path("results/balance/push"),
                   help="folder of the push grids, one per run folder name")
    p.add_argument("--law-push", type=Path, default=Path("results/balance/push/linear"),
                   help="the linear law's push grid")
    p.add_argument("--train", action="store_true", help="train the rows' missing runs")
    p.add_argument("--workers", type=int, default=2, help="workers of a run trained here")
    p.add_argument("--out", type=Path, default=Path("results/balance/ablation.csv"),
                   help="the per-run table (CSV)")
    ns = p.parse_args(argv)
    law_j50 = read_j50(ns.law_push)
    rows, differences = [], []
    for label, (template, options) in ROWS.items():
        for seed in ns.seeds:
            folder = ns.root / template.format(seed=seed)
            if ns.train and not (folder / "summary.json").exists():
                train(options, seed, folder, ns.workers, ns.root / "reference-cache")
            if not (folder / "summary.json").exists():
                rows.append({"row": label, "seed": seed, "run": folder.name, "met": "not run"})
                continue
            try:
                check_folder(label, options, seed, folder)
                rows.append(run_row(label, seed, folder, ns.push_root, law_j50))
            except (ValueError, OSError) as exc:
                raise SystemExit(str(exc)) from None
            default = ns.root / ROWS[next(iter(ROWS))][0].format(seed=seed)
            if options and (default / "summary.json").exists():
                rng = np.random.default_rng([BOOTSTRAP_SEED, seed, zlib.crc32(label.encode())])
                differences.append({"row": label, "seed": seed,
                                    **paired(folder, default, rng)})
    table = pd.DataFrame(rows).astype({k: "Int64" for k in INTEGER_COLUMNS}, errors="ignore")
    ns.out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(ns.out, index=False)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 40)
    print(table.to_string(index=False))
    if not table[table["met"] != "not run"].empty:
        print("\nper row, pooled over its runs (targets: runs that met each):")
        print(pooled(table).to_string(index=False))
    if differences:
        print("\nchampion minus the default's champion on the same seeds "
              "(chatter share, RMS cm; mean [bootstrap 95 %], * excludes 0):")
        print(pd.DataFrame(differences).to_string(index=False))
    return table


if __name__ == "__main__":
    main()
