"""A champion's command at zero error, θ(0, 0), against the asymmetry of its push tolerance.

For each run folder, prints each agent's θ(0, 0) (degrees: the posture the champion holds
when the ZMP error and its rate are zero) and, from its push grid
(``<push-root>/<run folder name>/push_recovery_j50.csv``, ``benchmarks/push_recovery.py``),
J50 forward minus backward and left minus right (N·s). Then the rank correlation of the
sagittal offset with the forward-minus-backward difference, with its exact permutation
p-value (two-sided, all orderings of the runs).

    python experiments/offset_push.py results/balance/tracking-gafrl-c-seed{0,1,2,3}
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.workers.reporting.balance_targets import read_j50
from biped_marl.workers.evaluation.statistics import spearman_rho


def offsets(run: Path) -> dict[str, float]:
    """θ(0, 0) per agent (degrees) of a run folder's champion (``policy.json``)."""
    policy = json.loads((run / "policy.json").read_text())
    return {agent: float(actor_from_genome(policy["actor_kind"], spec["genome"]).act(0.0, 0.0))
            for agent, spec in policy["agents"].items()}


def permutation_p(first: list[float], second: list[float]) -> float:
    """Share of the orderings of ``second`` whose |ρ| is at least the observed one."""
    observed = abs(spearman_rho(first, second))
    rhos = [abs(spearman_rho(first, list(p))) for p in itertools.permutations(second)]
    return float(np.mean([r >= observed - 1e-12 for r in rhos]))


def main(argv: list[str] | None = None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="run folders with a push grid each")
    p.add_argument("--push-root", type=Path, default=Path("results/balance/push"))
    ns = p.parse_args(argv)
    if len(ns.runs) > 8:
        raise SystemExit(f"at most 8 runs (the exact test enumerates orderings), got "
                         f"{len(ns.runs)}")
    rows = []
    for run in ns.runs:
        j50 = read_j50(ns.push_root / run.name)
        if j50 is None:
            raise SystemExit(f"{ns.push_root / run.name} holds no push grid")
        rows.append({"run": run.name, **{f"theta00_{a}_deg": v for a, v in offsets(run).items()},
                     "j50_forward_minus_backward_ns": j50["forward"] - j50["backward"],
                     "j50_left_minus_right_ns": j50["left"] - j50["right"]})
    for r in rows:
        print("  ".join(f"{k} {v:+.2f}" if isinstance(v, float) else str(v)
                        for k, v in r.items()))
    if len(rows) >= 3:
        x = [r["theta00_agent_x_deg"] for r in rows]
        d = [r["j50_forward_minus_backward_ns"] for r in rows]
        if len(set(x)) == 1 or len(set(d)) == 1:
            print("sagittal θ(0, 0) against J50 forward − backward: no rank correlation "
                  "(one of the two is the same on every run)")
            return rows
        print(f"sagittal θ(0, 0) against J50 forward − backward: Spearman ρ = "
              f"{spearman_rho(x, d):+.2f}, exact p = {permutation_p(x, d):.3f} "
              f"({len(rows)} runs)")
    return rows


if __name__ == "__main__":
    main()
