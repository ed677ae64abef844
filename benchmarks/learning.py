"""Does the GA + critic learn a controller that balances on seeds it never saw?

Trains each agent type with the default robust protocol for run seeds 0 and 1, on the default
task, and prints every final champion's held-out record (50 seeds, 120 s each) beside the two
references walked on the same seeds: the untrained expert (Table 3) and the linear law (3, 1).
For each controller it prints successes with a Wilson 95 % interval, the training cost in
simulated and wall seconds, the local gains at the origin (x plane, y plane), the balance
quality of ``workers.evaluation.quality`` per plane (chatter: the share of control steps whose measured
ZMP jumps more than 4 cm; the RMS ZMP tracking error; Sm, the amplitude-weighted mean
frequency of the command θ), and
``vs_linear``: the champion against the linear law on the same seeds (seeds only the law walks
/ seeds only the champion walks, and the two-sided exact McNemar p-value).

``--ablate`` trains gafrl-c on run seed 0 with one robust component removed at a time.

The target runs are the reproduction's robust runs (``gafrl-reproduce`` trains the same
configs into the same folders): they go to ``--runs`` (default ``results/paper/robust``), their
references to ``<runs>/../references``. Ablation runs and the tables go to ``--out`` (default
``results/learning``). A finished run (one with summary.json) is read, not retrained, and the
table says so; a checkpointed one is resumed.

    python benchmarks/learning.py                 # the targets (8 runs)
    python benchmarks/learning.py --ablate        # the ablation (one run per row besides the default)
    python benchmarks/learning.py --report-only   # tabulate finished runs, train nothing
    python benchmarks/learning.py --train-args "--partner best" \
        --runs results/learning/partner-best --references results/paper/references \
        --table partner_best.csv                  # a protocol variant
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

import pandas as pd

TARGET_TYPES = ("gafrl-a", "gafrl-b", "gafrl-c", "garl")
"""The agent types of the targets (the GA types, GAFRL first)."""
RUN_SEEDS = (0, 1)
TARGETS = {"gafrl-a": 45, "gafrl-b": 45, "gafrl-c": 45, "garl": 40}
"""Held-out successes of 50 each final champion must reach (the learning issue)."""
ABLATIONS = {
    "robust (default)": [],
    "no common seeds": ["--no-common-seeds"],
    "critic-only ranking": ["--ranking", "critic"],
    "value ranking (no smooth windows)": ["--ranking", "value"],
    "smooth windows before survival": ["--ranking", "smooth-first"],
    "no tracking grade (graded, the earlier default)": ["--ranking", "graded"],
    "binary smooth windows": ["--ranking", "smooth"],
    "stop at the first success": ["--stop-on-success"],
    "inverse r-hat ranking (the earlier default)": ["--ranking", "survival"],
    "tracking ranking (no critic)": ["--ranking", "tracking"],
    "champion by walks alone": ["--champion", "validated"],
    "paper's reach": ["--init-noise", "0.1", "--mutation-range", "1",
                      "--mutation-probability", "0.1"],
    "argmax champion": ["--champion", "argmax"],
    "champion as partner": ["--partner", "champion", "--validation-top-k", "1"],
    "index pairing": ["--pairing", "index"],
    "task push timing": ["--window-push-interval-s", "0"],
}
"""Each ablation removes or reorders one component of the robust protocol (its options)."""


def run(out: Path, agent: str, seed: int, extra: list[str], cache: Path,
        workers: int | None, budget: float | None, held_out: int | None = None,
        train: bool = True) -> tuple[dict, str]:
    """Train (or resume, or read) one run through the reproduction's runner
    (``reproduce.train_or_read``); return its summary and how it was obtained.
    FileNotFoundError for an unfinished run when ``train`` is False."""
    from biped_marl.workers.cli import parse_train_args
    from biped_marl.workers.reporting.reproduce import train_or_read

    if not train and not (out / "summary.json").exists():
        raise FileNotFoundError(out)
    argv = ["--agent", agent, "--seed", str(seed), "--out", str(out), "--quiet",
            "--reference-cache", str(cache), *extra]
    if workers:
        argv += ["--workers", str(workers)]
    if budget:
        argv += ["--max-sim-seconds", str(budget)]
    if held_out:
        argv += ["--held-out-seeds", str(held_out)]
    config, _, _ = parse_train_args(argv)
    if not (out / "summary.json").exists():
        print(f"--- {agent} seed {seed} {' '.join(extra)} -> {out}", file=sys.stderr,
              flush=True)
    return train_or_read(config)


def versus_linear(out: Path, cache: Path) -> str:
    """The champion against the linear law on the same held-out seeds: seeds only the law
    walks / seeds only the champion walks, and the exact McNemar p-value ("" when the law's
    walks of this code are not cached)."""
    from biped_marl.workers.evaluation.held_out import cached_reference_rows
    from biped_marl.workers.training.run_folder import load_run
    from biped_marl.workers.evaluation.statistics import discordant, mcnemar_exact

    config, _ = load_run(out)
    linear = cached_reference_rows("linear", config.env_config_dict(), config.seed,
                                   config.held_out_seeds, config.max_walk_time_s, cache)
    if linear is None:
        return ""
    law = {int(r["seed"]): bool(r["success"]) for r in linear}
    mine = {int(r["seed"]): bool(r["success"]) for r in pd.read_csv(out / "held_out.csv")
            .to_dict("records")}
    only_law, only_champion = discordant([law[s] for s in mine], list(mine.values()))
    return f"{only_law}/{only_champion} p={mcnemar_exact(only_law, only_champion):.2f}"


def rows_of(label: str, agent: str, seed: int, summary: dict, how: str, out: Path,
            cache: Path) -> list:
    """Table rows: the champion, then the references."""
    timings = pd.read_csv(out / "timings.csv")
    wall = float(timings["total_s"].sum())
    rows = []
    for entry in summary["held_out"]:
        is_champion = entry["controller"] == "champion"
        rows.append({
            "run": label, "agent": agent, "seed": seed,
            "controller": entry["controller"],
            "held_out": f"{entry['successes']}/{entry['seeds']}",
            "wilson_95": f"[{entry['wilson_low']:.2f}, {entry['wilson_high']:.2f}]",
            "target": TARGETS.get(agent, "") if is_champion and label == "target" else "",
            "sim_s": round(summary["sim_seconds_total"]) if is_champion else "",
            "wall_s": round(wall) if is_champion else "",
            "iterations": summary["iterations"] if is_champion else "",
            "to_success": summary["iterations_to_success"] if is_champion else "",
            "gains_x": f"({entry['gain1_x']:.1f}, {entry['gain2_x']:.1f})",
            "gains_y": f"({entry['gain1_y']:.1f}, {entry['gain2_y']:.1f})",
            "chatter_x": round(entry.get("chatter_x_share", entry.get("chatter_share")), 3),
            "chatter_y": round(entry.get("chatter_y_share", math.nan), 3),
            "rms_x_cm": round(100 * entry["zmp_rms_x_m"], 2),
            "rms_y_cm": round(100 * entry["zmp_rms_y_m"], 2),
            "sm_x_hz": round(entry.get("smoothness_x_hz", math.nan), 2),
            "sm_y_hz": round(entry.get("smoothness_y_hz", math.nan), 2),
            "vs_linear": versus_linear(out, cache) if is_champion else "",
            "how": how if is_champion else "cached"})
    return rows


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/learning",
                   help="ablation runs and the printed tables (learning.csv, ablation.csv)")
    p.add_argument("--runs", default="results/paper/robust",
                   help="the target runs: the reproduction's robust runs")
    p.add_argument("--ablate", action="store_true", help="the ablation table instead")
    p.add_argument("--ablation-dir", default="results/learning/ablation",
                   help="where the ablation runs go, one folder per removed component")
    p.add_argument("--agents", default=",".join(TARGET_TYPES))
    p.add_argument("--seeds", default=",".join(map(str, RUN_SEEDS)))
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--max-sim-seconds", type=float, default=None,
                   help="override the training budget (default: gafrl-train's 56,000)")
    p.add_argument("--held-out-seeds", type=int, default=None,
                   help="override the held-out seed count (default: 50); for smoke tests")
    p.add_argument("--train-args", default="",
                   help="extra gafrl-train options for the target runs (a protocol variant; "
                        "give it its own --runs and --table)")
    p.add_argument("--references", default=None,
                   help="the reference cache (default: <runs>/../references)")
    p.add_argument("--table", default=None,
                   help="file name of the printed table under --out (default: learning.csv, "
                        "or ablation.csv with --ablate)")
    p.add_argument("--report-only", action="store_true",
                   help="train nothing: tabulate the finished runs and name the missing ones")
    ns = p.parse_args(argv)
    root, runs = Path(ns.out), Path(ns.runs)
    # the reproduction's reference cache: one for every run on these held-out seeds
    cache = Path(ns.references) if ns.references else runs.parent / "references"
    rows = []
    if ns.ablate:
        for label, extra in ABLATIONS.items():
            slug = label.split(" (")[0].replace(" ", "-").replace("'", "")
            # the default is the target run of gafrl-c, seed 0: trained once, used twice
            out = runs / "gafrl-c-seed0" if not extra else Path(ns.ablation_dir) / slug
            try:
                summary, how = run(out, "gafrl-c", 0, extra, cache, ns.workers,
                                   ns.max_sim_seconds, ns.held_out_seeds, not ns.report_only)
            except FileNotFoundError:
                print(f"not run: {label} ({out})")
                continue
            rows += [r for r in rows_of(label, "gafrl-c", 0, summary, how, out, cache)
                     if r["controller"] == "champion" or label == "robust (default)"]
    else:
        for seed in map(int, ns.seeds.split(",")):
            for agent in ns.agents.split(","):
                out = runs / f"{agent}-seed{seed}"
                try:
                    summary, how = run(out, agent, seed, shlex.split(ns.train_args), cache,
                                       ns.workers,
                                       ns.max_sim_seconds, ns.held_out_seeds,
                                       not ns.report_only)
                except FileNotFoundError:
                    print(f"not run: {agent} seed {seed} ({out})")
                    continue
                mine = rows_of("target", agent, seed, summary, how, out, cache)
                rows += [r for r in mine if r["controller"] == "champion"
                         or agent == ns.agents.split(",")[0]]
    table = pd.DataFrame(rows)
    with pd.option_context("display.max_columns", None, "display.width", 200):
        print(table.to_string(index=False))
    name = ns.table or ("ablation.csv" if ns.ablate else "learning.csv")
    root.mkdir(parents=True, exist_ok=True)
    table.to_csv(root / name, index=False)
    return table


if __name__ == "__main__":
    main()
