"""A run's fuzzy champion with its offset at the origin removed, walked on the run's held-out seeds.

The ASN's output is a centre of area over a partition of unity (``agents.asn``), so shifting
all 7 output centres by the same number of degrees shifts θ by it everywhere. This script
shifts each agent's centres by −θ(0, 0), so that zero ZMP error asks for zero correction,
and walks the result on the run's held-out seeds. It writes a folder that
``experiments/paired_quality.py`` reads beside the run (``config.json`` copied, the centred
``policy.json``, ``held_out.csv``), and prints each agent's offset and the walk count.

    python experiments/centred_champion.py results/balance/graded-gafrl-c-seed0 \\
        --out results/balance/centred-graded-gafrl-c-seed0
    python experiments/paired_quality.py results/balance/centred-graded-gafrl-c-seed0 \\
        results/balance/graded-gafrl-c-seed0
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.agents.asn import GENOME_SIZE, N_OUT
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.evaluation.controllers import load_policy
from biped_marl.workers.evaluation.held_out import evaluate_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import load_run


def centred(policy: dict) -> tuple[dict, dict]:
    """(the policy with each fuzzy agent's output centres shifted by −θ(0, 0), the offsets θ(0,
    0) in degrees by agent). ValueError for a policy whose actors are not fuzzy."""
    if policy["actor_kind"] != "fuzzy":
        raise ValueError(f"centring needs a fuzzy policy (the ASN), got actor kind "
                         f"{policy['actor_kind']!r}")
    agents, offsets = {}, {}
    for a in AGENTS:
        genome = np.array(policy["agents"][a]["genome"], dtype=float)
        offsets[a] = actor_from_genome("fuzzy", genome).act(0.0, 0.0)
        genome[GENOME_SIZE - N_OUT:] -= offsets[a]
        agents[a] = {**policy["agents"][a], "genome": genome}
    return {**policy, "agents": agents}, offsets


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a finished run folder of a fuzzy agent type")
    p.add_argument("--out", type=Path, required=True, help="the folder to write (new)")
    p.add_argument("--workers", type=int, default=2, help="Ray workers (default 2)")
    ns = p.parse_args(argv)
    if ns.out.exists():
        raise SystemExit(f"--out {ns.out} exists; choose a new folder")
    config, _ = load_run(ns.run)
    policy, offsets = centred(load_policy(ns.run / "policy.json"))
    for a in AGENTS:
        print(f"{a}: θ(0, 0) = {offsets[a]:+.3f}° removed; after: "
              f"{actor_from_genome('fuzzy', policy['agents'][a]['genome']).act(0.0, 0.0):+.2e}°")
    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        rows = evaluate_policy(pool, policy, config.seed, config.held_out_seeds,
                               config.max_walk_time_s)
    artifacts.write_replay(ns.out, ns.run, policy, rows, "the champion with each agent's "
                           "offset θ(0, 0) removed")
    print(f"centred champion of {ns.run}: {sum(r['success'] for r in rows)} of {len(rows)} "
          f"held-out seeds walked -> {ns.out}")
    return ns.out


if __name__ == "__main__":
    main()
