"""The walking demo: the biped walks with a simple linear balance law and writes a result.

Usage: ``biped-demo [--out results/demo] [--seconds 20] [--seed 0]``. It writes
``walk.csv`` (per control step: time, ZMP measured / desired / model and support bounds in both
planes) and ``summary.json`` (walk time, distance, success), and prints the summary.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class DemoArgs:
    """Options of the walking demo."""

    out: str = "results/demo"
    """Output directory."""
    seconds: float = 20.0
    """Walk length (s)."""
    seed: int = 0
    """Reset seed of the env."""
    k1: float = 3.0
    """Gain on the normalised ZMP error (degrees per unit)."""
    k2: float = 1.0
    """Gain on the normalised ZMP error rate (degrees per unit)."""


def walk_linear_law(seconds: float, seed: int, k1: float, k2: float) -> tuple[list, dict]:
    """Walk once on ``biped_walk_v1`` through the public PettingZoo API alone, with
    θ = −k1·obs0 − k2·obs1 (degrees) for both agents; return one row per control step (time,
    ZMP measured / desired / model and support bounds in m, θ in degrees, Eq. 12's r) and
    agent_x's last info (walk time, distance, fell, success)."""
    from biped_marl import biped_walk_v1

    from biped_marl.workers.evaluation.rollouts import trace_row

    if not seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {seconds}")
    env = biped_walk_v1.parallel_env(max_walk_time_s=seconds)
    obs, infos = env.reset(seed=seed)
    rows = []
    while env.agents:
        actions = {a: np.array([-k1 * obs[a][0] - k2 * obs[a][1]], np.float32)
                   for a in env.agents}
        obs, rewards, terms, truncs, infos = env.step(actions)
        row = trace_row(infos)
        for agent, plane in (("agent_x", "x"), ("agent_y", "y")):
            row.update({f"theta_{plane}_deg": float(actions[agent][0]),
                        f"r_crisp_{plane}": infos[agent]["r_crisp"]})
        rows.append(row)
    env.close()
    return rows, infos["agent_x"]


def run_demo(args: DemoArgs) -> dict:
    """Walk once with the linear law (``walk_linear_law``); write and return the summary."""
    import pandas as pd

    rows, last = walk_linear_law(args.seconds, args.seed, args.k1, args.k2)
    summary = {"walk_time_s": last["walk_time_s"], "distance_m": last["distance_m"],
               "planned_distance_m": last["planned_distance_m"], "fell": last["fell"],
               "success": last["success"], "seed": args.seed, "law": [args.k1, args.k2]}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(out / "walk.csv", index=False)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def main(argv: list[str] | None = None) -> None:
    """CLI entry point (``biped-demo``)."""
    parser = argparse.ArgumentParser(description="Walk the biped and write a short result.")
    defaults = DemoArgs()
    parser.add_argument("--out", default=defaults.out)
    parser.add_argument("--seconds", type=float, default=defaults.seconds)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--k1", type=float, default=defaults.k1)
    parser.add_argument("--k2", type=float, default=defaults.k2)
    ns = parser.parse_args(argv)
    summary = run_demo(DemoArgs(**vars(ns)))
    print(json.dumps(summary, indent=2))
    print(f"wrote {ns.out}/walk.csv and {ns.out}/summary.json")


if __name__ == "__main__":
    main()
