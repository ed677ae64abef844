"""Which ranking key sees how a genome balances? An instrument for the balance-quality fitness.

Takes a run folder's checkpointed population of one agent, pairs every genome with the other
agent's champion, and walks it
- on K scenario windows with the run's push timing (the GA's view): windows survived, and
  each candidate third key of the robust ranking: the critic's 1/(mean|r̂| + ε)
  (``survival``), the critic's mean value v(x) (``value``), the measured Table 4
  reinforcement (``tracking``), and the window's own RMS ZMP error and chatter in the agent's
  plane;
- on L walks of the task itself for T seconds (the truth): the agent's plane's chatter share
  and RMS ZMP error, and the walk time.

Among the genomes that survived every window (the ties the third key decides), it prints the
Spearman ρ of each key against the truth's chatter and RMS error (a key that sees balance
quality has ρ < 0 against both when higher is better).

    python experiments/quality_keys.py <run folder with checkpoint.json> --agent agent_x
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.rollouts import FITNESS_EPSILON
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.evaluation.seeds import QUALITY_KEYS, derived_seed
from biped_marl.workers.evaluation.statistics import spearman_rho
from biped_marl.workers.evaluation.tasks import make_rollout_task

PURPOSE = QUALITY_KEYS
"""Seed purpose of this instrument, apart from every training stream and instrument."""
KEYS = ("critic_inverse_abs_r_hat", "critic_value", "tracking_reward", "window_rms_m",
        "window_chatter")
"""The candidate third keys (the last two: lower is better, so they enter negated)."""


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="a run folder with checkpoint.json")
    p.add_argument("--agent", default="agent_x", choices=AGENTS)
    p.add_argument("--windows", type=int, default=6, help="K scenario windows")
    p.add_argument("--walks", type=int, default=3, help="L walks of the task")
    p.add_argument("--walk-s", type=float, default=40.0)
    p.add_argument("--workers", type=int, default=2)
    ns = p.parse_args(argv)
    config, state = load_run(ns.run, need_state=True)
    kind = config.actor_kind
    agent, other = ns.agent, AGENTS[1 - AGENTS.index(ns.agent)]
    plane = "x" if agent == "agent_x" else "y"
    population = state["ga"][agent]["population"]
    window_seeds = [derived_seed(config.seed, PURPOSE, 0, k) for k in range(ns.windows)]
    walk_seeds = [derived_seed(config.seed, PURPOSE, 1, k) for k in range(ns.walks)]

    def tasks(seeds, seconds, disturbances=None):
        out = []
        for g in population:
            for s in seeds:
                out.append(make_rollout_task(
                    kind, {agent: g, other: np.asarray(state["champion"][other])},
                    state["critics"], s, seconds, len(out), disturbances=disturbances,
                    keep_transitions=False))
        return out

    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        windows = pool.map(tasks(window_seeds, config.window_s,
                                 config.window_disturbances_dict()))
        walks = pool.map(tasks(walk_seeds, ns.walk_s))
    k, m = len(window_seeds), len(walk_seeds)
    rows = []
    for i in range(len(population)):
        w, v = windows[i * k:(i + 1) * k], walks[i * m:(i + 1) * m]
        rows.append({
            "windows_survived": sum(not r.fell for r in w),
            "critic_inverse_abs_r_hat": 1 / (np.mean([r.agents[agent].mean_abs_r_hat
                                                      for r in w]) + FITNESS_EPSILON),
            "critic_value": np.mean([r.agents[agent].mean_value for r in w]),
            "tracking_reward": np.mean([r.agents[agent].mean_tracking_reward for r in w]),
            "window_rms_m": -np.mean([r.quality[f"zmp_rms_{plane}_m"] for r in w]),
            "window_chatter": -np.mean([r.quality[f"chatter_{plane}_share"] for r in w]),
            "walk_s": np.mean([r.walk_time_s for r in v]),
            "truth_chatter": np.mean([r.quality[f"chatter_{plane}_share"] for r in v]),
            "truth_rms_cm": 100 * np.mean([r.quality[f"zmp_rms_{plane}_m"] for r in v])})
    table = pd.DataFrame(rows)
    print(f"{ns.run}, generation {state['generation']}, {agent} genomes with the {other} "
          f"champion; {k} windows of {config.window_s:g} s, {m} walks of {ns.walk_s:g} s")
    print(table.round(3).sort_values("critic_value").to_string())
    tied = table[table["windows_survived"] == k]
    print(f"\namong the {len(tied)} genomes that survived every window, Spearman rho of each "
          f"key (higher is better) against the walks':")
    for key in KEYS:
        print(f"  {key:>26}: chatter {spearman_rho(tied[key], tied['truth_chatter']):+.2f}, "
              f"RMS error {spearman_rho(tied[key], tied['truth_rms_cm']):+.2f}, walk time "
              f"{spearman_rho(tied[key], tied['walk_s']):+.2f}")
    return table


if __name__ == "__main__":
    main()
