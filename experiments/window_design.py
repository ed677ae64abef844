"""Which training window tells a good balance law from a poor one? An instrument.

The robust protocol ranks genomes by the K short windows they survive. A window is useful only
if laws that walk the 120 s task survive it more often than laws that do not. This walks a
set of controllers on N seeds of their own (apart from every training, validation and
held-out stream) and prints, per controller, the windows survived of N and the mean time:

- ``task``: W s windows of the task itself (pushes every 4–8 s);
- ``dense``: W s windows with the task's pushes packed every U(I/2, I) s (the robust
  protocol's default, I = ``--push-interval``);
- ``dense×s`` (with ``--push-scales``): dense windows whose push impulses are s times the
  task's, windows that stay hard when most genomes survive the task's pushes;
- ``walk`` (with ``--walk-seeds``): 120 s walks of the task, the truth to predict.

Controllers: the linear laws θ = −(k1·x1 + k2·x2) of a small grid, the untrained expert, and
with ``--run FOLDER`` that run's champion, plus the champion's planes each paired with the
linear law (3, 1) in the other plane, which shows which plane limits it.

    python experiments/window_design.py --seeds 30 --walk-seeds 20 --run results/paper/robust/gafrl-c-seed0
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.agents.asn import expert_genome
from biped_marl.agents.linear_law import REFERENCE_GAINS
from biped_marl.workers.training.config import train_config
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.held_out import reference_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.evaluation.seeds import WINDOW_DESIGN, derived_seed
from biped_marl.workers.evaluation.statistics import spearman_rho
from biped_marl.workers.evaluation.tasks import make_rollout_task

PURPOSE = WINDOW_DESIGN
"""Seed purpose of this instrument, apart from every training stream."""
GRID = [(3.0, 1.0), (1.5, 0.5), (4.5, 1.0), (6.0, 1.0), (9.0, 1.0), (3.0, 3.0), (3.0, 6.0),
        (2.0, 5.0), (6.0, 6.0)]
"""Linear laws (k1 on Δzmp, k2 on Δżmp; degrees per unit)."""


def controllers(runs: list[Path], runs_only: bool = False) -> dict:
    """name -> (actor kinds by agent, genomes by agent); ``runs_only``: the runs' champions
    and the law (3, 1) alone, without the grid, the expert and the per-plane pairings."""
    grid = GRID[:1] if runs_only else GRID
    out = {f"linear {k1:g},{k2:g}": (dict.fromkeys(AGENTS, "linear"),
                                     dict.fromkeys(AGENTS, np.array([k1, k2])))
           for k1, k2 in grid}
    if not runs_only:
        out["expert"] = (dict.fromkeys(AGENTS, "fuzzy"),
                         dict.fromkeys(AGENTS, expert_genome()))
    linear = np.array(REFERENCE_GAINS)
    for run in runs:
        policy = json.loads((run / "policy.json").read_text())
        kind = policy["actor_kind"]
        champion = {a: np.asarray(policy["agents"][a]["genome"], dtype=float) for a in AGENTS}
        name = "champion" if len(runs) == 1 else f"champion {run.name}"
        out[name] = (dict.fromkeys(AGENTS, kind), champion)
        if runs_only:
            continue
        out[f"{name} x + linear y"] = ({"agent_x": kind, "agent_y": "linear"},
                                       {"agent_x": champion["agent_x"], "agent_y": linear})
        out[f"linear x + {name} y"] = ({"agent_x": "linear", "agent_y": kind},
                                       {"agent_x": linear, "agent_y": champion["agent_y"]})
    return out


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=30, help="N windows per controller")
    p.add_argument("--window-s", type=float, default=8.0)
    p.add_argument("--push-interval", type=float, default=2.0)
    p.add_argument("--push-scales", default="",
                   help="comma-separated impulse scales of extra dense kinds, e.g. 1.5,2")
    p.add_argument("--walk-seeds", type=int, default=0, help="120 s walks per controller")
    p.add_argument("--run", type=Path, action="append", default=[],
                   help="a run folder with policy.json (repeatable)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs-only", action="store_true",
                   help="walk only the --run champions (run or replay folders) and the law "
                        "(3, 1)")
    ns = p.parse_args(argv)
    config = train_config(window_push_interval_s=ns.push_interval)
    dense = config.window_disturbances_dict()
    critics = reference_policy("linear", config.env_config_dict())["critics"]
    window_seeds = [derived_seed(PURPOSE, 0, k) for k in range(ns.seeds)]
    walk_seeds = [derived_seed(PURPOSE, 1, k) for k in range(ns.walk_seeds)]
    table = controllers(ns.run, ns.runs_only)
    kinds = [("task", window_seeds, ns.window_s, None),
             ("dense", window_seeds, ns.window_s, dense)]
    for scale in (float(s) for s in ns.push_scales.split(",") if s.strip()):
        if not scale > 0:
            raise SystemExit(f"--push-scales: each scale must be > 0, got {scale!r}")
        scaled = {**dense, "push_impulse_ns": tuple(scale * v for v in dense["push_impulse_ns"])}
        kinds.append((f"dense×{scale:g}", window_seeds, ns.window_s, scaled))
    if walk_seeds:
        kinds.append(("walk", walk_seeds, config.max_walk_time_s, None))
    tasks, keys = [], []
    for name, (actor_kinds, genomes) in table.items():
        for label, seeds, seconds, ranges in kinds:
            for seed in seeds:
                tasks.append(make_rollout_task(actor_kinds, genomes, critics, seed, seconds,
                                               len(tasks), disturbances=ranges))
                keys.append((name, label))
    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        results = pool.map(tasks, chunk=1)
    rows = {}
    for (name, label), r in zip(keys, results):
        row = rows.setdefault(name, {"controller": name})
        row.setdefault(f"{label}_survived", 0)
        row.setdefault(f"{label}_time", [])
        row[f"{label}_survived"] += int(not r.fell)
        row[f"{label}_time"].append(r.walk_time_s)
    for row in rows.values():
        for label, *_ in kinds:
            row[f"{label}_time"] = round(float(np.mean(row[f"{label}_time"])), 1)
    frame = pd.DataFrame(list(rows.values()))
    print(f"{ns.seeds} windows of {ns.window_s:g} s (task timing; pushes every "
          f"U({ns.push_interval / 2:g}, {ns.push_interval:g}) s for dense)"
          + (f"; {ns.walk_seeds} walks of {config.max_walk_time_s:g} s" if walk_seeds else ""))
    print(frame.to_string(index=False))
    if walk_seeds:
        for label, *_ in kinds[:-1]:
            rho = spearman_rho(frame[f"{label}_survived"], frame["walk_survived"])
            print(f"Spearman rho({label} windows survived, walks survived) = {rho:.2f}")
    return frame


if __name__ == "__main__":
    main()
