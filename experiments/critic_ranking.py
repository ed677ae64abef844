"""How well does the robust ranking predict a long walk? An instrument for the critic.

Takes a run folder's checkpointed population of one agent, pairs every genome with the other
agent's champion, and walks it
- on K fresh scenario windows (the GA's view, with the run's push timing): windows
  survived, and the agent's critic score 1/(mean|r̂| + ε) under the checkpointed critic;
- on L other seeds for T seconds (the truth to predict): the mean walk time.

It prints each genome's local gains beside these, then the Spearman ρ of each ranking key
against the long walk, and, among the genomes that survived every window (the ties that the
critic decides), the ρ of the critic score against the genome's gains.

    python experiments/critic_ranking.py results/paper/robust/gafrl-c-seed0 --agent agent_y
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.agents.agent_types import actor_from_genome, get_agent_type
from biped_marl.agents.linear_law import local_gains
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.rollouts import FITNESS_EPSILON
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.evaluation.seeds import CRITIC_RANKING, derived_seed
from biped_marl.workers.evaluation.statistics import spearman_rho
from biped_marl.workers.evaluation.tasks import make_rollout_task

PURPOSE = CRITIC_RANKING
"""Seed purpose of this instrument, apart from every training stream."""


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="a run folder with checkpoint.json")
    p.add_argument("--agent", default="agent_y", choices=AGENTS)
    p.add_argument("--windows", type=int, default=6, help="K scenario windows")
    p.add_argument("--window-s", type=float, default=8.0)
    p.add_argument("--walks", type=int, default=6, help="L long walks")
    p.add_argument("--walk-s", type=float, default=60.0)
    p.add_argument("--workers", type=int, default=2)
    ns = p.parse_args(argv)
    run = Path(ns.run)
    config, state = load_run(run, need_state=True)
    kind = get_agent_type(config.agent_type).actor
    agent = ns.agent
    other = AGENTS[1 - AGENTS.index(agent)]
    population = state["ga"][agent]["population"]
    window_seeds = [derived_seed(config.seed, PURPOSE, 0, k) for k in range(ns.windows)]
    walk_seeds = [derived_seed(config.seed, PURPOSE, 1, k) for k in range(ns.walks)]

    def tasks(seeds, seconds, disturbances=None):
        out = []
        for n, (g, s) in enumerate((g, s) for g in population for s in seeds):
            out.append(make_rollout_task(
                kind, {agent: g, other: np.asarray(state["champion"][other])},
                state["critics"], s, seconds, n, disturbances=disturbances))
        return out

    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        # the windows the run's GA saw (its push timing), the walks of the task itself
        windows = pool.map(tasks(window_seeds, ns.window_s, config.window_disturbances_dict()))
        walks = pool.map(tasks(walk_seeds, ns.walk_s))
    k, m = len(window_seeds), len(walk_seeds)
    rows = []
    for i, genome in enumerate(population):
        w, v = windows[i * k:(i + 1) * k], walks[i * m:(i + 1) * m]
        g1, g2 = local_gains(actor_from_genome(kind, genome))
        rows.append({"gain1": g1, "gain2": g2, "windows_survived": sum(not r.fell for r in w),
                     "critic": 1 / (np.mean([r.agents[agent].mean_abs_r_hat for r in w])
                                    + FITNESS_EPSILON),
                     "long_walk_s": np.mean([r.walk_time_s for r in v])})
    table = pd.DataFrame(rows)
    print(f"{run}, generation {state['generation']}, {agent} genomes with the {other} "
          f"champion; {k} windows of {ns.window_s:g} s, {m} walks of {ns.walk_s:g} s")
    print(table.round(2).sort_values("critic").to_string())
    for key in ("windows_survived", "critic"):
        print(f"rho({key}, long walk) = {spearman_rho(table[key], table['long_walk_s']):.2f}")
    tied = table[table["windows_survived"] == k]
    print(f"among the {len(tied)} that survived every window: "
          f"rho(critic, gain1) = {spearman_rho(tied['critic'], tied['gain1']):.2f}, "
          f"rho(critic, gain2) = {spearman_rho(tied['critic'], tied['gain2']):.2f}, "
          f"rho(critic, long walk) = {spearman_rho(tied['critic'], tied['long_walk_s']):.2f}")
    return table


if __name__ == "__main__":
    main()
