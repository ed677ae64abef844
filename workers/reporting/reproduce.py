"""Reproduce the paper's Table 5 and Figs. 10–14 over run seeds (``gafrl-reproduce``).

``gafrl-reproduce --quick`` is the main job of a fresh clone (``workers/reporting/quick.py``): a short
robust gafrl-c run whose champion walks 20 held-out seeds beside the expert and the linear
law, into ``results/quick/`` (not committed).

Without ``--quick`` it runs, into ``--out`` (``results/paper``), one folder per run,
``<protocol>/<agent>-seed<k>``:

- garl and gafrl-a/b/c under the ``paper`` protocol and the FRL baselines, on ``--run-seeds``
  (0–4: they stop at their first 120 s walk, so they are cheap);
- gafrl-a/b/c under ``robust`` on ``--robust-run-seeds`` (0–4), then garl and the CMA-ES and
  linear-law baselines on ``--baseline-run-seeds`` (0–2), each capped by
  ``--max-sim-seconds``; each of these runs also writes its learning curve
  (``workers/training/curve.py``).

A finished run is skipped and named, a checkpointed one resumed, an absent one started; one
line per run reports it with an ETA from the throughput measured so far. Then it writes
``table5.csv`` / ``table5.md`` and ``ordering.csv`` (``workers/reporting/table5.py``), the figures
(``workers/reporting/figures.py``), the learning curves over run seeds of the robust runs
(``workers/reporting/learning_report.py``) and a short ``README.md`` with both tables.
"""

from __future__ import annotations

import json
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from biped_marl.agents.agent_types import FRL_TYPES, GA_TYPES

from biped_marl.workers.training.config import TrainConfig, train_config
from biped_marl.workers.training.config import changed as changed_config
from biped_marl.workers.reporting.reproduce_report import ASSUMED_SIM_S_PER_WALL_S, held_out_sim_seconds

CMAES_TYPE = "cmaes-fuzzy"
GAFRL_TYPES = ("gafrl-a", "gafrl-b", "gafrl-c")
"""The paper's GAFRL types, cases II–IV of Table 5: the robust half's main runs."""


@dataclass(frozen=True)
class ReproduceArgs:
    """Options of the reproduction."""

    out: str = "results/paper"
    """Directory for the runs (``<protocol>/<agent>-seed<k>``), tables and figures."""
    run_seeds: str = "0-4"
    """Run seeds of the paper-protocol and FRL runs ("0-4" or "0,2,5")."""
    robust_run_seeds: str = "0-4"
    """Run seeds of the robust-protocol gafrl-a, gafrl-b and gafrl-c runs."""
    baseline_run_seeds: str = "0-2"
    """Run seeds of the robust-protocol garl, CMA-ES and ga-linear runs."""
    protocols: str = "paper,robust"
    """Which halves of the plan to run: "paper" (the paper-protocol and FRL runs), "robust"
    (the robust and CMA-ES runs), or both."""
    workers: int = 2
    """Ray actors per run."""
    max_generations: int = 20
    """Iteration limit of a paper-protocol or FRL run (20, with 10 held-out seeds for these
    runs, keeps the worst case of the whole reproduction under 12 h at 36 simulated s per
    wall s, the robust runs' measured rate; they mostly stop within a few iterations)."""
    max_sim_seconds: float = TrainConfig.max_sim_seconds
    """Training budget of a robust or CMA-ES run (simulated s; the gafrl-train default)."""
    population: int = 100
    """GA population of the paper protocol (paper: 100)."""
    paper_held_out_seeds: int = 10
    """Held-out seeds of each paper-protocol and FRL run."""
    robust_held_out_seeds: int = 50
    """Held-out seeds of each robust and CMA-ES run."""
    frl: bool = True
    """Also run the four FRL baselines (Fig. 12)."""
    cmaes: bool = True
    """Also run the CMA-ES and ga-linear baselines of the robust protocol."""
    report_only: bool = False
    """Train nothing: tabulate and plot the finished runs, and name the others."""
    quick: bool = False
    """Run the quick main job instead (module docstring)."""


def parse_seeds(text: str) -> list[int]:
    """ "0-4" -> [0, 1, 2, 3, 4]; "0,2" -> [0, 2]. ValueError naming the text otherwise."""
    seeds: list[int] = []
    try:
        for part in str(text).split(","):
            low, _, high = part.strip().partition("-")
            first, last = int(low), int(high) if high else int(low)
            if first < 0 or last < first:
                raise ValueError
            seeds += range(first, last + 1)
    except ValueError:
        raise ValueError(f"run seeds must look like '0-4' or '0,2,5' (non-negative, "
                         f"ascending ranges), got {text!r}") from None
    return sorted(set(seeds))


def plan(args: ReproduceArgs) -> list[TrainConfig]:
    """Every run of the reproduction, in the order it runs (cheap protocols first)."""
    out = Path(args.out)
    runs = []
    paper_types = GA_TYPES + (FRL_TYPES if args.frl else ())
    baselines = ("garl",) + ((CMAES_TYPE, "ga-linear") if args.cmaes else ())
    halves = [h.strip() for h in str(args.protocols).split(",")]
    if not halves or any(h not in ("paper", "robust") for h in halves):
        raise ValueError(f"protocols must be 'paper', 'robust' or 'paper,robust', got "
                         f"{args.protocols!r}")
    for seed in parse_seeds(args.run_seeds) if "paper" in halves else []:
        for agent in paper_types:
            runs.append(train_config(
                agent_type=agent, protocol="paper", seed=seed, workers=args.workers,
                population=args.population, max_generations=args.max_generations,
                held_out_seeds=args.paper_held_out_seeds,
                out=str(out / "paper" / f"{agent}-seed{seed}"),
                reference_cache=str(out / "references")))
    robust = [(seed, agent) for seed in parse_seeds(args.robust_run_seeds)
              for agent in GAFRL_TYPES]
    robust += [(seed, agent) for seed in parse_seeds(args.baseline_run_seeds)
               for agent in baselines]
    for seed, agent in robust if "robust" in halves else []:
        runs.append(train_config(
            agent_type=agent, protocol="robust", seed=seed, workers=args.workers,
            max_sim_seconds=args.max_sim_seconds, max_generations=1000,
            held_out_seeds=args.robust_held_out_seeds,
            out=str(out / "robust" / f"{agent}-seed{seed}"),
            reference_cache=str(out / "references")))
    return runs


def worst_case_sim_seconds(config: TrainConfig) -> float:
    """An upper estimate of a run's simulated seconds, its held-out walks included (a
    robust run may overshoot its budget by one generation, about 5,000 s)."""
    held_out = config.held_out_seeds * config.max_walk_time_s
    if config.protocol == "robust":
        return config.max_sim_seconds + 5000.0 + held_out
    if config.agent_spec.learning == "frl":
        return config.max_generations * config.max_walk_time_s + held_out
    per_generation = config.options.population * config.options.window_s \
        + config.max_walk_time_s
    return config.max_generations * per_generation + held_out


def plan_worst_case(runs: list[TrainConfig]) -> float:
    """Worst-case simulated seconds of a plan: every run's, plus the two references, walked
    once per (run seed, held-out count) and cached."""
    reference_sets = {(c.seed, c.held_out_seeds, c.max_walk_time_s) for c in runs}
    return sum(worst_case_sim_seconds(c) for c in runs) + sum(
        2 * count * walk for _, count, walk in reference_sets)


def train_or_read(config: TrainConfig, progress: bool = False) -> tuple[dict, str]:
    """One planned run: its summary and how it was obtained: "read" (finished before),
    "resumed" (from its checkpoint) or "trained" (from the start)."""
    from biped_marl.workers.pool.ray_pool import WorkerPool
    from biped_marl.workers.training.run_folder import RunFolder
    from biped_marl.workers.training.trainer import Trainer

    run_dir = Path(config.out)
    if (run_dir / "summary.json").exists():
        return json.loads((run_dir / "summary.json").read_text()), "read"
    resume = (run_dir / "checkpoint.json").exists()
    folder = RunFolder(run_dir)
    saved = folder.open(config.result_affecting(), resume=resume, overwrite=not resume)
    with WorkerPool(config.env_config_dict(), workers=config.pool_workers(),
                    address=config.address) as pool:
        summary = Trainer(config, pool, progress=progress).run(folder=folder, saved=saved)
    return summary, "resumed" if resume else "trained"


def _applicable(config: TrainConfig, overrides: dict) -> dict:
    """The ``overrides`` (fields and recipe options) that apply to ``config``: a recipe option
    that the run's protocol does not have is left out (the paper runs of a smoke plan)."""
    from biped_marl.workers.training.recipes import all_option_names, option_names

    others = set(all_option_names()) - set(option_names(config.protocol))
    return {k: v for k, v in overrides.items() if k not in others}


def run_all(args: ReproduceArgs, overrides: dict | None = None) -> list:
    """Run (or skip, or resume) every planned run, then write the tables and figures.
    ``overrides`` replaces TrainConfig fields of every run (small smoke runs in the tests).
    Returns the RunRecords."""
    from biped_marl.workers.pool.ray_pool import shared_local_ray
    from biped_marl.workers.reporting.reproduce_report import run_cost
    from biped_marl.workers.reporting.table5 import RunRecord

    runs = [changed_config(c, **_applicable(c, overrides)) if overrides else c for c in plan(args)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stale = stale_runs(runs, args.report_only)
    remaining = plan_worst_case(runs)
    print(f"{len(runs)} runs, at most {remaining:,.0f} simulated s in all, about "
          f"{remaining / ASSUMED_SIM_S_PER_WALL_S / 3600:.1f} h at "
          f"{ASSUMED_SIM_S_PER_WALL_S:g} simulated s per wall s", flush=True)
    records, costs, simulated, wall = [], [], 0.0, 0.0
    to_train = [c for c in runs if not (Path(c.out) / "summary.json").exists()]
    one_ray = (shared_local_ray(to_train[0].pool_workers(), to_train[0].address)
               if to_train and not args.report_only else nullcontext())
    with one_ray:  # one local Ray for all the runs: no start and stop per run
        for k, config in enumerate(runs, 1):
            run_dir = Path(config.out)
            name = f"{config.protocol} {config.agent_type} seed {config.seed}"
            remaining -= worst_case_sim_seconds(config)
            if (run_dir / "summary.json").exists():
                summary = json.loads((run_dir / "summary.json").read_text())
                note = (f"; STALE: its config differs from the current default in "
                        f"{', '.join(stale[config.out])}" if config.out in stale else "")
                print(f"[{k}/{len(runs)}] {name}: finished before, skipped ({run_dir}){note}",
                      flush=True)
            elif args.report_only:
                print(f"[{k}/{len(runs)}] {name}: not finished, left out ({run_dir})", flush=True)
                continue
            else:
                started = time.perf_counter()
                summary, how = train_or_read(config)
                took = time.perf_counter() - started
                spent = summary["sim_seconds_total"] + held_out_sim_seconds(run_dir)
                simulated, wall = simulated + spent, wall + took
                rate = simulated / wall if wall > 0 else ASSUMED_SIM_S_PER_WALL_S
                print(f"[{k}/{len(runs)}] {name}: {how}, "
                      f"{summary['sim_seconds_total']:,.0f} simulated s in {took / 60:.1f} min, "
                      f"held-out {summary['held_out_successes']}/{summary['held_out_seeds']}; "
                      f"ETA at most {remaining / rate / 3600:.1f} h ({rate:.0f} simulated s per "
                      f"wall s so far)", flush=True)
            records.append(RunRecord.from_summary(summary, stale.get(config.out, ())))
            costs.append(run_cost(config))
    if not records:
        print("no finished run to tabulate")
        return records
    write_reports(out, records, costs)
    return records


def stale_runs(runs: list, report_only: bool) -> dict:
    """Run folder -> the fields in which its finished run differs from the plan, checked
    before any training; RunFolderError for such a folder unless ``report_only``."""
    from biped_marl.workers.training.run_folder import RunFolder, RunFolderError

    stale = {}
    for config in runs:
        run_dir = Path(config.out)
        if (run_dir / "summary.json").exists():
            changed = RunFolder(run_dir).finished_config_differs(config.result_affecting())
            if changed and not report_only:
                raise RunFolderError(
                    f"{run_dir} holds a finished run of another config (it differs in "
                    f"{changed}); move it away or use another --out")
            if changed:
                stale[config.out] = changed
    return stale


def write_reports(out: Path, records: list, costs: list) -> None:
    """Table 5, the cost tables, the figures and, when robust runs have curves, the
    learning-curve report (outside learners' walked runs, ``OUTSIDE_RUNS``, beside)."""
    from biped_marl.workers.reporting.figures import plot_figures
    from biped_marl.workers.reporting.reproduce_report import write_costs, write_tables

    write_tables(out, records, write_costs(out, costs))
    plot_figures(out)
    if list((out / "robust").glob("*/curve.csv")):
        from biped_marl.workers.reporting.learning_report import write_report
        folders = [out / "robust"] + [out / d for d in OUTSIDE_RUNS
                                      if list((out / d).glob("*/curve.csv"))]
        write_report(folders, out)


OUTSIDE_RUNS = ("ppo",)
"""Folders of ``--out`` whose runs an outside learner trained (``benchmarks/ppo_baseline.py
--out <out>/ppo/<run> --evaluate``); the learning curves report them beside the robust runs."""
FLAGS = {"frl": "--no-frl", "cmaes": "--no-cmaes", "report_only": "--report-only",
         "quick": "--quick"}
"""Boolean options: the first two switch a default-on part off, the others switch on."""

