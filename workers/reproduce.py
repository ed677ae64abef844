"""Reproduce the paper's Table 5 and Figs. 10–14 into ``results/`` (``gafrl-reproduce``).

``gafrl-reproduce --quick`` is the main job of a fresh clone: one robust gafrl-c run (run seed
0, population 12, a budget of 12,000 simulated seconds, about 10 minutes on 2 cores), whose
champion walks 10 held-out seeds beside the expert and the linear law. It writes
``results/quick/`` (not committed) and promises no success.

Without ``--quick``, for each agent type it runs ``gafrl-train`` with the ``paper`` protocol
(local Ray, 2 workers by default), then:

- ``table5.csv`` / ``table5.md``: iterations to a 120 s walk per type, beside the paper's
  88, 59, 50, 33 (Table 5), plus held-out success rates and experience used;
- ``fig10_output_mfs.png``: gafrl-c agent_x's output MFs, initial and learned (Fig. 10);
- ``fig11_learning_curves.png``: champion walk time per iteration, GA types (Fig. 11);
- ``fig12_ga_vs_frl.png``: GA against FRL per case, per iteration and per simulated
  second (Fig. 12), when the FRL types were run;
- ``fig13_zmp_type_b.png``, ``fig14_zmp_type_c.png``: ZMP tracking of the final champions of
  types B and C (Figs. 13–14).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from biped_marl.agents.paper import TABLE5_ITERATIONS

from .config import TrainConfig

GA_TYPES = ("garl", "gafrl-a", "gafrl-b", "gafrl-c")
FRL_TYPES = ("frl-nn", "frl-a", "frl-b", "frl-c")


@dataclass(frozen=True)
class ReproduceArgs:
    """Options of the reproduction."""

    out: str = "results"
    """Directory for the runs (one sub-directory per type), tables and figures."""
    seed: int = 0
    """Run seed shared by all types."""
    workers: int = 2
    """Ray actors per run."""
    max_generations: int = 50
    """Iteration limit per run (50 keeps the whole reproduction near an hour on 2 cores)."""
    population: int = 100
    """GA population (paper: 100)."""
    frl: bool = True
    """Also run the four FRL baselines (Fig. 12)."""
    resume: bool = False
    """Resume runs that were stopped."""
    success_trials: int = 1
    """Champion trials that must all succeed for an iteration to count (paper: 1)."""
    quick: bool = False
    """Run the quick main job instead (module docstring)."""


QUICK = {"agent": "gafrl-c", "seed": 0, "population": 12, "max_sim_seconds": 12000.0,
         "held_out_seeds": 10, "max_generations": 100}
"""The quick main job: robust gafrl-c with a small population and budget."""


def run_quick(out: Path, workers: int) -> dict:
    """Train (or resume, or read) the quick job; print its champion against the references."""
    from .pool import WorkerPool
    from .run_folder import RunFolder
    from .training import Trainer

    config = TrainConfig(**QUICK, workers=workers, out=str(out))
    folder = RunFolder(out)
    if (out / "summary.json").exists():
        print(f"{out} holds a finished quick run; showing it (delete the folder to train again)")
        summary = json.loads((out / "summary.json").read_text())
    else:
        resume = (out / "checkpoint.json").exists()
        saved = folder.open(config.result_affecting(), resume=resume, overwrite=not resume)
        print(f"{'resuming' if resume else 'training'} robust gafrl-c (population "
              f"{config.population}, budget {config.max_sim_seconds:.0f} simulated s) -> {out}",
              flush=True)
        with WorkerPool(config.env_config_dict(), workers=workers) as pool:
            summary = Trainer(config, pool).run(folder=folder, saved=saved)
    for row in summary["held_out"]:
        print(f"{row['controller']:>9}: {row['successes']}/{row['seeds']} held-out seeds walked "
              f"120 s (Wilson 95 % [{row['wilson_low']:.2f}, {row['wilson_high']:.2f}]), "
              f"median walk {row['median_walk_s']:.1f} s")
    return summary


def run_all(args: ReproduceArgs) -> dict:
    """Train every type (skipping finished runs unless resuming) and write tables and figures."""
    from .pool import WorkerPool
    from .training import Trainer

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    types = GA_TYPES + (FRL_TYPES if args.frl else ())
    from .run_folder import RunFolder

    summaries = {}
    for name in types:
        run_dir = out / name
        summary_path = run_dir / "summary.json"
        if summary_path.exists():
            print(f"skipping {name}: {run_dir} holds a finished run", flush=True)
            summaries[name] = json.loads(summary_path.read_text())
            continue
        config = TrainConfig(agent=name, protocol="paper", seed=args.seed,
                             workers=args.workers, population=args.population,
                             max_generations=args.max_generations,
                             success_trials=args.success_trials, out=str(run_dir),
                             held_out_seeds=10)
        resume = (run_dir / "checkpoint.json").exists()
        folder = RunFolder(run_dir)
        saved = folder.open(config.result_affecting(), resume=resume, overwrite=not resume)
        with WorkerPool(config.env_config_dict(), workers=args.workers) as pool:
            print(f"{'resuming' if resume else 'training'} {name} -> {run_dir}", flush=True)
            summaries[name] = Trainer(config, pool).run(folder=folder, saved=saved)
    write_table5(out, summaries)
    plot_figures(out, types)
    return summaries


def write_table5(out: Path, summaries: dict) -> None:
    """Table 5 against the paper, as CSV and Markdown."""
    import pandas as pd

    rows = []
    for name, s in summaries.items():
        rows.append({"agent": name, "iterations_to_120s": s["iterations_to_success"],
                     "paper_iterations": TABLE5_ITERATIONS.get(name),
                     "held_out_success_rate": s["held_out_success_rate"],
                     "iterations_run": s["iterations"],
                     "sim_seconds_total": round(s["sim_seconds_total"], 1),
                     "episodes_total": s["episodes_total"]})
    table = pd.DataFrame(rows)
    table.to_csv(out / "table5.csv", index=False)
    try:
        text = table.to_markdown(index=False)
    except ImportError:  # pandas needs the optional 'tabulate' for Markdown
        text = table.to_string(index=False)
    (out / "table5.md").write_text(text + "\n")
    print(table.to_string(index=False))


def plot_figures(out: Path, types: tuple[str, ...]) -> None:
    """Figs. 10–14 from the runs' files."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    curves = {n: pd.read_csv(out / n / "generations.csv") for n in types
              if (out / n / "generations.csv").exists()}
    fig, ax = plt.subplots(figsize=(7, 4))
    for n in GA_TYPES:
        if n in curves:
            ax.plot(curves[n]["generation"], curves[n]["champion_walk_time_s"], marker=".",
                    label=n)
    ax.set(xlabel="iteration", ylabel="champion walk time (s)",
           title="Learning curves (cf. paper Fig. 11)")
    ax.axhline(120, color="grey", lw=0.8, ls="--")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig11_learning_curves.png", dpi=120)
    plt.close(fig)

    if any(n in curves for n in FRL_TYPES):
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for ga, frl in zip(GA_TYPES, FRL_TYPES):
            for n, style in ((ga, "-"), (frl, "--")):
                if n in curves:
                    c = curves[n]
                    axes[0].plot(c["generation"], c["champion_walk_time_s"], style, label=n)
                    axes[1].plot(c["sim_seconds_total"], c["champion_walk_time_s"], style,
                                 label=n)
        axes[0].set(xlabel="iteration", ylabel="walk time (s)", title="GA vs FRL (Fig. 12)")
        axes[1].set(xlabel="simulated experience (s)", ylabel="walk time (s)", xscale="log",
                    title="per unit of experience")
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "fig12_ga_vs_frl.png", dpi=120)
        plt.close(fig)

    if (out / "gafrl-c" / "export_final.npz").exists():
        from biped_marl.agents.fuzzy import memberships
        first = np.load(out / "gafrl-c" / "export_initial.npz")
        last = np.load(out / "gafrl-c" / "export_final.npz")
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        grid = np.linspace(-11, 11, 441)
        for ax, data, title in ((axes[0], first, "(a) initial"), (axes[1], last, "(b) learned")):
            centres = data["agent_x/actor/output_centres_deg"]
            ax.plot(grid, memberships(grid, centres))
            ax.set(ylabel="membership", title=f"{title}: {np.round(centres, 2).tolist()}")
        axes[1].set(xlabel="θx (degrees)")
        fig.suptitle("gafrl-c agent_x output MFs (cf. paper Fig. 10)")
        fig.tight_layout()
        fig.savefig(out / "fig10_output_mfs.png", dpi=120)
        plt.close(fig)

    for n, fig_name, label in (("gafrl-b", "fig13_zmp_type_b.png", "type B, crisp feedback"),
                               ("gafrl-c", "fig14_zmp_type_c.png", "type C, fuzzy feedback")):
        path = out / n / "zmp_last.csv"
        if not path.exists():
            continue
        trace = pd.read_csv(path)
        window = trace[(trace["time_s"] >= 10) & (trace["time_s"] <= 16)]
        if window.empty:
            window = trace
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(window["time_s"], window["zmp_x_m"], label="measured ZMP")
        ax.plot(window["time_s"], window["desired_x_m"], label="desired ZMP")
        ax.fill_between(window["time_s"], window["support_x_min_m"], window["support_x_max_m"],
                        color="grey", alpha=0.2, label="support area S_x")
        ax.set(xlabel="time (s)", ylabel="x (m)", title=f"Sagittal ZMP tracking, {label}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / fig_name, dpi=120)
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``gafrl-reproduce``."""
    d = ReproduceArgs()
    p = argparse.ArgumentParser(prog="gafrl-reproduce", description=__doc__.splitlines()[0])
    p.add_argument("--out", default=d.out)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--workers", type=int, default=d.workers)
    p.add_argument("--max-generations", type=int, default=d.max_generations)
    p.add_argument("--population", type=int, default=d.population)
    p.add_argument("--no-frl", dest="frl", action="store_false")
    p.add_argument("--resume", action="store_true",
                   help="(kept for old scripts) checkpointed runs are always resumed")
    p.add_argument("--success-trials", type=int, default=d.success_trials)
    p.add_argument("--quick", action="store_true",
                   help="the quick main job: one robust gafrl-c run, about 10 minutes")
    ns = p.parse_args(argv)
    args = replace(d, **vars(ns))
    if args.quick:
        out = Path(args.out if args.out != d.out else "results/quick")
        from .run_folder import RunFolderError
        try:
            TrainConfig(**QUICK, workers=args.workers, out=str(out))
            run_quick(out, args.workers)
        except (ValueError, RunFolderError) as exc:
            p.error(str(exc))
        return 0
    try:  # validate before any Ray start
        TrainConfig(agent="garl", protocol="paper", seed=args.seed, workers=args.workers,
                    population=args.population, max_generations=args.max_generations,
                    success_trials=args.success_trials)
    except ValueError as exc:
        p.error(str(exc))
    run_all(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
