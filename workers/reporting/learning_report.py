"""Learning curves over run seeds, as RL results are reported (``gafrl-curves``).

Every robust run writes ``curve.csv`` (``workers.training.curve``): its champion's walks of the first
``CURVE_SEEDS`` held-out seeds at fixed simulated times. Over the run seeds of a learner,
each point gets the mean and the interquartile mean (IQM) of the runs' walk rates, with
stratified-bootstrap 95 % intervals over the runs (``statistics.stratified_bootstrap``).
The law (3, 1) and the untrained expert walk the same seeds (the runs' reference caches):
their rates are flat lines. Sample efficiency is the first point at which a learner's IQM
walk rate comes within ``WITHIN_OF_LAW`` of the law's IQM on the same run seeds; its
interval is that point's spread over bootstrap resamples of the run seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from biped_marl.workers.reporting.balance_targets import cached_walks
from biped_marl.workers.training.curve import CURVE_FILE
from biped_marl.workers.evaluation.statistics import iqm, stratified_bootstrap

WITHIN_OF_LAW = 0.05
"""How close (walk-rate points, as a share) a learner's IQM must come to the law's."""
RESAMPLES = 2000
"""Bootstrap resamples of the run seeds."""
REPORT_SEED = 20261223
"""Seed of the report's bootstrap generator (a report's own stream)."""
LEARNER_ORDER = ("gafrl-c", "gafrl-b", "gafrl-a", "garl", "cmaes-fuzzy", "ga-linear")
"""The learners in the order the tables list them (the paper's IV, III, II, I first)."""


def load_curves(runs_dirs: Path | list[Path]):
    """Every run folder under ``runs_dirs`` (one folder of run folders, or several) holding
    a curve.csv: one row per (run, point), with the learner, run seed and the law's and
    expert's walks of the same seeds."""
    import pandas as pd

    dirs = [runs_dirs] if isinstance(runs_dirs, (str, Path)) else list(runs_dirs)
    frames = []
    for folder in [f for d in dirs
                   for f in sorted(p.parent for p in Path(d).glob(f"*/{CURVE_FILE}"))]:
        who = _identity(folder)
        curve = pd.read_csv(folder / CURVE_FILE)
        count = int(curve["seeds"].iloc[-1])
        refs = {}
        for name in ("linear", "expert"):
            rows = cached_walks(who["reference_cache"], name, who["seed"], who["held_out_seeds"])
            if rows is None:
                raise ValueError(f"{folder}: its reference cache holds no {name} walks of its "
                                 f"held-out seeds; run the folder's command again to walk them")
            refs[name] = float(rows["success"].head(count).astype(bool).mean())
        curve = curve.assign(agent=who["learner"], seed=who["seed"], run=folder.name,
                             rate=curve["successes"] / curve["seeds"],
                             law_rate=refs["linear"], expert_rate=refs["expert"])
        frames.append(curve)
    if not frames:
        raise ValueError(f"{', '.join(map(str, dirs))}: no run folder with a {CURVE_FILE}")
    return pd.concat(frames, ignore_index=True)


def _identity(folder: Path) -> dict:
    """The learner, run seed, reference cache and held-out count of a run folder: a
    gafrl-train run's config.json, or an outside learner's run.json
    (``workers.reporting.outside_runs``)."""
    from biped_marl.workers.reporting.outside_runs import curve_identity
    from biped_marl.workers.training.run_folder import load_run, recorded_path

    outside = curve_identity(folder)
    if outside is not None:
        return outside
    config, _ = load_run(folder)
    cache = recorded_path(folder, config.reference_cache) if config.reference_cache else folder
    return {"learner": config.agent_type, "seed": config.seed, "reference_cache": cache,
            "held_out_seeds": config.held_out_seeds}


def _point_order(curves) -> list[float]:
    return sorted(curves["point_s"].unique())


def aggregate(curves, rng: np.random.Generator) -> list[dict]:
    """One row per (learner, point): runs, mean simulated seconds at the point, the mean and
    IQM walk rates with stratified-bootstrap 95 % intervals, and the law's and expert's
    IQM rates on the same run seeds."""
    out = []
    for agent in _learners(curves):
        mine = curves[curves["agent"] == agent]
        for point in _point_order(mine):
            at = mine[mine["point_s"] == point]
            rates = at["rate"].to_numpy()
            mean = stratified_bootstrap([rates], np.mean, rng, RESAMPLES)
            middle = stratified_bootstrap([rates], iqm, rng, RESAMPLES)
            out.append({"agent": agent, "point_s": point, "runs": len(at),
                        "sim_seconds": float(at["sim_seconds"].mean()),
                        "mean": mean[0], "mean_low": mean[1], "mean_high": mean[2],
                        "iqm": middle[0], "iqm_low": middle[1], "iqm_high": middle[2],
                        "law_iqm": iqm(at["law_rate"].to_numpy()),
                        "expert_iqm": iqm(at["expert_rate"].to_numpy())})
    return out


def _learners(curves) -> list[str]:
    present = list(curves["agent"].unique())
    return [a for a in LEARNER_ORDER if a in present] + sorted(
        a for a in present if a not in LEARNER_ORDER)


def first_within(points: list[float], rates: np.ndarray, law: np.ndarray) -> float:
    """The first point at which the IQM of ``rates`` (points × runs) comes within
    ``WITHIN_OF_LAW`` of the IQM of ``law`` (runs); inf if none does."""
    bar = iqm(law) - WITHIN_OF_LAW
    for point, row in zip(points, rates):
        if iqm(row) >= bar - 1e-12:
            return point
    return float("inf")


def sample_efficiency(curves, rng: np.random.Generator) -> list[dict]:
    """Per learner: the first point within ``WITHIN_OF_LAW`` of the law's IQM, and its 95 %
    interval over bootstrap resamples of the run seeds (inf: never within the budget)."""
    out = []
    for agent in _learners(curves):
        mine = curves[curves["agent"] == agent]
        points = _point_order(mine)
        table = mine.pivot(index="point_s", columns="seed", values="rate").loc[points]
        if table.isna().any().any():
            continue  # a run without every point (another budget or an older curve)
        rates = table.to_numpy()
        law = mine.groupby("seed")["law_rate"].first()[table.columns].to_numpy()
        draws = []
        for _ in range(RESAMPLES):
            pick = rng.integers(0, len(law), len(law))
            draws.append(first_within(points, rates[:, pick], law[pick]))
        low, high = np.quantile(draws, [0.025, 0.975], method="inverted_cdf")
        out.append({"agent": agent, "runs": len(law),
                    "first_within_law_s": first_within(points, rates, law),
                    "low_s": float(low), "high_s": float(high)})
    return out


def _seconds(value: float) -> str:
    return "not within the budget" if not np.isfinite(value) else f"{value:,.0f}"


def markdown(rows: list[dict], efficiency: list[dict]) -> str:
    """The curve table and the sample-efficiency table as Markdown."""
    lines = ["| learner | point (s) | runs | mean walk rate [95 %] | IQM [95 %] | law IQM | "
             "expert IQM |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['agent']} | {r['point_s']:,.0f} | {r['runs']} | {r['mean']:.2f} "
                     f"[{r['mean_low']:.2f}, {r['mean_high']:.2f}] | {r['iqm']:.2f} "
                     f"[{r['iqm_low']:.2f}, {r['iqm_high']:.2f}] | {r['law_iqm']:.2f} | "
                     f"{r['expert_iqm']:.2f} |")
    lines += ["", f"Simulated seconds at which each learner's IQM held-out walk rate first "
              f"comes within {WITHIN_OF_LAW:.2f} of the law's (95 % bootstrap interval over "
              f"run seeds):", "", "| learner | runs | first within the law's | 95 % |",
              "|---|---|---|---|"]
    for e in efficiency:
        lines.append(f"| {e['agent']} | {e['runs']} | {_seconds(e['first_within_law_s'])} | "
                     f"[{_seconds(e['low_s'])}, {_seconds(e['high_s'])}] |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], path: Path) -> Path:
    """Held-out walk rate (IQM, with its 95 % band) against simulated seconds, one band per
    learner, the law's and the expert's IQM as flat lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for agent in dict.fromkeys(r["agent"] for r in rows):
        mine = [r for r in rows if r["agent"] == agent]
        x = [r["point_s"] for r in mine]
        ax.plot(x, [r["iqm"] for r in mine], marker="o", label=f"{agent} ({mine[0]['runs']} runs)")
        ax.fill_between(x, [r["iqm_low"] for r in mine], [r["iqm_high"] for r in mine],
                        alpha=0.15)
    law = iqm([r["law_iqm"] for r in rows])
    expert = iqm([r["expert_iqm"] for r in rows])
    ax.axhline(law, color="black", ls="--", lw=1, label=f"law (3, 1), IQM {law:.2f}")
    ax.axhline(expert, color="grey", ls=":", lw=1, label=f"untrained expert, IQM {expert:.2f}")
    ax.set(xlabel="simulated seconds of training", ylabel="held-out walk rate (IQM)",
           ylim=(0, 1.02), title="Learning curves over run seeds (95 % stratified bootstrap)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def write_report(runs_dirs: Path | list[Path], out: Path) -> dict:
    """learning_curves.csv, learning_curves.md and learning_curves.png in ``out``, from the
    run folders under ``runs_dirs``."""
    import pandas as pd

    curves = load_curves(runs_dirs)
    rng = np.random.default_rng(np.random.SeedSequence(REPORT_SEED))
    rows = aggregate(curves, rng)
    efficiency = sample_efficiency(curves, rng)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(out / "learning_curves.csv", index=False, float_format="%.6g")
    (out / "learning_curves.md").write_text(markdown(rows, efficiency))
    plot(rows, out / "learning_curves.png")
    return {"rows": rows, "efficiency": efficiency}


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``gafrl-curves``."""
    p = argparse.ArgumentParser(prog="gafrl-curves", description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="*", default=["results/paper/robust"],
                   help="folders of run folders (default: results/paper/robust); outside "
                        "learners' folders (workers/reporting/outside_runs.py) count too")
    p.add_argument("--out", default="results/paper", help="where the report goes")
    ns = p.parse_args(argv)
    try:
        report = write_report([Path(r) for r in ns.runs], Path(ns.out))
    except ValueError as exc:
        p.error(str(exc))
    print(markdown(report["rows"], report["efficiency"]), end="")
    print(json.dumps({"wrote": [str(Path(ns.out) / f"learning_curves.{e}")
                                for e in ("csv", "md", "png")]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
