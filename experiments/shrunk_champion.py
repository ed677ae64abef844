"""A run's champion shrunk toward its search's start, walked on the run's held-out seeds.

The law-start champions lose held-out seeds that their start walks (55 against 11 over 29
runs, ``start_walks.py --table``), seeds that a downhill side push decides at the margin, and
a departure from the start in either plane loses them. Their tracking gain over the law has
slack (RMS error 0.2–0.5 cm under it). Does half the departure keep the walks and enough of
the tracking? This is a champion rule applied after the search, so its result is what a run
with the rule (``gafrl-train --champion-shrink F``) returns, bit for bit: the search does not
see it.

Each agent's actor is decoded (the ASN's centres sorted, and mirrored under the odd surface;
a linear law's two gains), and its parameters become (1 − f)·s + f·c, with c the champion's and
s the start's (the run's ``--start``, decoded as the run's actors are). Sorted groups stay
sorted and mirrored ones mirrored, so the result is an actor of the run's kind, f = 0 being
the start pair and f = 1 the champion. It writes a folder that ``paired_quality.py`` and
``balance_targets.py`` read beside the run (the run's ``config.json``, the shrunk
``policy.json``, its ``held_out.csv``, and ``held_out_summary.csv`` with the run's expert and
law rows on the same seeds, from its reference cache), and prints the walks.

    python experiments/shrunk_champion.py results/balance/law-odd-capped-gafrl-a-seed2 \\
        --fraction 0.5 --out results/balance/half-law-odd-capped-gafrl-a-seed2
    python benchmarks/push_recovery.py --seeds 3 --phases 4 \\
        --controller results/balance/half-law-odd-capped-gafrl-a-seed2 \\
        --out results/balance/push/half-law-odd-capped-gafrl-a-seed2
    python experiments/balance_targets.py results/balance/half-law-odd-capped-gafrl-a-seed2
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from biped_marl.agents.agent_types import get_agent_type, shrunk_toward_start, start_genome
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.reporting.balance_targets import law_rows
from biped_marl.workers.evaluation.controllers import REFERENCES, load_policy, reference_policy
from biped_marl.workers.evaluation.held_out import evaluate_policy, summarise
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import load_run


def shrunk_policy(run: Path, fraction: float) -> dict:
    """The run's champion policy with each agent's actor shrunk toward the run's start by
    ``fraction`` (``agent_types.shrunk_toward_start``, as ``--champion-shrink`` returns it).
    ValueError for a run whose actors have no start (NN actors start at random), that is
    not of the robust protocol, or whose policy is already shrunk (``champion_shrink``)."""
    config, _ = load_run(run)
    actor = get_agent_type(config.agent_type).actor
    if config.protocol != "robust" or actor not in ("fuzzy", "linear"):
        raise ValueError(f"{run}: shrinking toward the start needs a robust run of a fuzzy or "
                         f"linear actor, got {config.agent_type!r} under --protocol "
                         f"{config.protocol}")
    if config.champion_shrink != 1:
        raise ValueError(f"{run}: its policy.json is already its champion shrunk by "
                         f"{config.champion_shrink} (champion_shrink); shrink a run trained "
                         f"with --champion-shrink 1")
    policy = load_policy(run / "policy.json")
    start = start_genome(actor, config.start)
    kind = policy["actor_kind"]
    agents = {a: {**policy["agents"][a], "genome": shrunk_toward_start(
        kind, policy["agents"][a]["genome"], start, fraction)} for a in AGENTS}
    return {**policy, "agents": agents}


def summary_rows(run: Path, policy: dict, rows: list[dict]) -> list[dict]:
    """held_out_summary.csv's rows for the replay: its champion (``rows``), then the run's
    references (``REFERENCES``) summarised on the same seeds from the run's reference cache.
    ValueError naming the reference when the cache lacks its walks on those seeds."""
    config, _ = load_run(run)
    seeds = [int(r["seed"]) for r in rows]
    out = [summarise("champion", rows, policy)]
    for name in REFERENCES:
        walks = law_rows(run, name)
        if walks is None or not set(seeds) <= set(walks.index):
            raise ValueError(f"{run}: its reference cache holds no {name!r} walks on its "
                             f"held-out seeds")
        picked = walks.loc[seeds].reset_index().to_dict("records")
        out.append(summarise(name, picked, reference_policy(name, config.env_config_dict())))
    return out


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a finished robust run of a fuzzy or linear actor")
    p.add_argument("--fraction", type=float, default=0.5,
                   help="share of the champion's departure from the start kept (default 0.5)")
    p.add_argument("--out", type=Path, required=True, help="the folder to write (new)")
    p.add_argument("--seeds", type=int, default=None,
                   help="walk only the first N of the run's held-out seeds (default all)")
    p.add_argument("--workers", type=int, default=2, help="Ray workers (default 2)")
    ns = p.parse_args(argv)
    if ns.out.exists():
        raise SystemExit(f"--out {ns.out} exists; choose a new folder")
    config, _ = load_run(ns.run)
    count = config.held_out_seeds if ns.seeds is None else ns.seeds
    if not 1 <= count <= config.held_out_seeds:
        raise SystemExit(f"--seeds must lie in 1..{config.held_out_seeds} (the run's "
                         f"held-out seeds), got {count}")
    policy = shrunk_policy(ns.run, ns.fraction)
    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        rows = evaluate_policy(pool, policy, config.seed, count, config.max_walk_time_s)
    summary = summary_rows(ns.run, policy, rows)
    artifacts.write_replay(ns.out, ns.run, policy, rows, f"the champion shrunk toward the "
                           f"start {config.start!r} by the fraction {ns.fraction}")
    artifacts.write_table(ns.out / "held_out_summary.csv", summary)
    champion = pd.read_csv(ns.run / "held_out.csv")[:count]
    print(f"{ns.run.name} shrunk by {ns.fraction}: {sum(bool(r['success']) for r in rows)} of "
          f"{len(rows)} held-out seeds walked (the champion {int(champion['success'].sum())}) "
          f"-> {ns.out}")
    return ns.out


if __name__ == "__main__":
    main()
