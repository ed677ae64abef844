"""Which critic ranks genomes best? A sweep of the critic's warm-up, learning rate and horizon.

The robust ranking is (windows survived, time survived, the agent's critic score
1/(mean|r̂| + ε)); the critic breaks the ties of the survival keys. This measures, for each
critic setting, how well that ranking predicts the validation walk (the truth the champion is
chosen on), so that the defaults can be picked by measurement.

A GA rollout's actions do not depend on the critic (no action modifier in GA evaluation), so
r̂ is a function of a window's transitions and the critic's parameters. The sweep therefore
simulates once and replays the critics offline:

1. The run's generation-0 populations (built as ``gafrl-train`` builds them, or read from a
   run folder's checkpoint with ``--run``), each genome walking with the other agent's
   champion (the starting genome).
2. Training data: the same genomes on ``--train-generations`` sets of K fresh windows (the
   GA's window length and push timing). A critic that has learned from w of them stands for a
   critic warmed up on w generations.
3. Scoring: K other fresh windows, the GA's view of each genome.
4. Truth: L validation-style walks of 120 s on the task itself; the mean walk time.

For each (γ, β, w) the agent type's starting critic (Table 4 on the feedback's scale, which
depends on γ, or the AHC's random weights) learns by TD from the first w training sets in
task order, then scores the scoring windows. Printed per setting: Spearman ρ between the
validation walk time and the full robust key, the critic score alone, and the critic score
among the genomes that survived every scoring window (the ties the critic decides); w = 0
with β irrelevant is the untrained critic. The row "run" (with ``--run``) is the run's own
checkpointed critic. First a check: the offline r̂ of the critic the windows were walked
with reproduces the rollouts' own mean|r̂|.

    python experiments/critic_sweep.py --agent-type gafrl-c --seed 2 --out early.csv
    python experiments/critic_sweep.py --run RUN_FOLDER --out late.csv
    python experiments/critic_sweep.py --report early.csv late.csv   # the spread per table
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.agents.agent_types import get_agent_type, initial_critic, initial_search
from biped_marl.agents.critics import AHCCritic, FuzzyCritic, critic_from_dict
from biped_marl.agents.paper import BETA, GAMMA
from biped_marl.workers.training.config import TrainConfig
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.rollouts import (FALL_PENALTY, FITNESS_EPSILON, capped_mean_abs,
                                           missing_steps)
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.protocols import ranks, survival_key
from biped_marl.workers.training.run_folder import load_run
from biped_marl.workers.evaluation.seeds import WINDOW_DESIGN, CRITIC, GA, agent_rng, derived_seed
from biped_marl.workers.evaluation.statistics import spearman_rho
from biped_marl.workers.evaluation.tasks import make_rollout_task
from biped_marl.workers.training.trainer import Trainer

PURPOSE = WINDOW_DESIGN
"""Seed purpose of this instrument, apart from every training stream (and critic_ranking's)."""


def td_errors(critic, t: dict) -> np.ndarray:
    """r̂ of every transition of one window under ``critic`` (Eq. 3; r − v(x) on a fall)."""
    if isinstance(critic, FuzzyCritic):
        v, v_next = critic.values(t["x"]), critic.values(t["x_next"])
    else:
        v = np.array([critic.value(x) for x in t["x"]])
        v_next = np.array([critic.value(x) for x in t["x_next"]])
    return np.where(t["failed"], t["r"] - v, t["r"] + critic.gamma * v_next - v)


def window_mean_abs(critic, window, agent: str, window_steps: int) -> float:
    """A window's mean|r̂| as the rollout scores it: |r̂| saturated at 1, and 1 for every
    step after a fall."""
    r_hat = td_errors(critic, window.agents[agent].transitions)
    total = float(np.minimum(np.abs(r_hat[:window_steps]), FALL_PENALTY).sum())
    return capped_mean_abs(total, missing_steps(window.steps, window_steps, window.fell),
                           window_steps)


def starting_critic(agent_type, seed: int, k: int, gamma: float, beta: float):
    """The type's starting critic with horizon γ and learning rate β (β_h too for AHC)."""
    critic = initial_critic(agent_type, agent_rng(seed, CRITIC, k))
    if isinstance(critic, FuzzyCritic):
        return FuzzyCritic.from_table4(agent_type.feedback, gamma, beta)
    return AHCCritic(critic.a, critic.b, critic.c, gamma, beta, beta)


def learn(critic, windows: list, agent: str) -> None:
    """TD updates over the windows' transitions in task order (the training loop's)."""
    for w in windows:
        Trainer._learn(critic, w.agents[agent].transitions)


def report(paths: list[str]) -> pd.DataFrame:
    """One line per sweep table: how far the critic's setting moves each ρ (min–max over the
    settings), and how many genomes the critic decides among."""
    rows = []
    for path in paths:
        table = pd.read_csv(path)
        swept = table[table["warmup"].astype(str) != "run"]
        row = {"table": path, "settings": len(swept.groupby(["gamma", "beta", "warmup"],
                                                            dropna=False)),
               "ties_x_y": "/".join(str(int(table[table["agent"] == a]["ties"].iloc[0]))
                                    for a in AGENTS)}
        means = swept.groupby(["gamma", "beta", "warmup"], dropna=False)[
            ["rho_key", "rho_survival", "rho_critic", "rho_critic_ties"]].mean()
        for column in means:
            row[column] = f"{means[column].min():.2f}..{means[column].max():.2f}"
        rows.append(row)
    out = pd.DataFrame(rows)
    print("ρ against the mean validation walk, mean over the two agents, min..max over the "
          "critic settings:")
    print(out.to_string(index=False))
    return out


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--report", nargs="+", metavar="CSV",
                   help="print the spread of finished sweep tables and exit")
    p.add_argument("--agent-type", default="gafrl-c")
    p.add_argument("--seed", type=int, default=0, help="run seed of the populations")
    p.add_argument("--run", help="take populations, partners and critic from this run folder")
    p.add_argument("--windows", type=int, default=6, help="K windows per set")
    p.add_argument("--train-generations", type=int, default=4)
    p.add_argument("--walks", type=int, default=4, help="L validation-style walks")
    p.add_argument("--walk-s", type=float, default=120.0)
    p.add_argument("--gammas", default="0.8,0.9,0.95,0.99")
    p.add_argument("--betas", default="0.02,0.2,1.0")
    p.add_argument("--warmups", default="0,1,2,4", help="training sets learned from")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", help="write the table here (csv)")
    ns = p.parse_args(argv)
    if ns.report:
        return report(ns.report)
    gammas = [float(v) for v in ns.gammas.split(",")]
    betas = [float(v) for v in ns.betas.split(",")]
    warmups = sorted(int(v) for v in ns.warmups.split(","))
    if warmups[-1] > ns.train_generations or warmups[0] < 0:
        raise ValueError(f"--warmups must lie in [0, --train-generations="
                         f"{ns.train_generations}], got {ns.warmups!r}")
    if ns.run:
        run = Path(ns.run)
        config, state = load_run(run, need_state=True)
        populations = {a: np.asarray(state["ga"][a]["population"]) for a in AGENTS}
        partners = {a: np.asarray(state["champion"][a]) for a in AGENTS}
        run_critics = state["critics"]
        label = f"{run}, generation {state['generation']}"
    else:
        config = TrainConfig(agent_type=ns.agent_type, seed=ns.seed)
        populations, partners, run_critics = {}, {}, {}
        for k, a in enumerate(AGENTS):
            ga = initial_search(config.agent_spec, config.ga_config(), agent_rng(config.seed, GA, k))
            partners[a] = ga.population[0].copy()
            populations[a] = ga.ask()
            run_critics[a] = initial_critic(config.agent_spec,
                                            agent_rng(config.seed, CRITIC, k)).to_dict()
        label = f"{config.agent_type} run seed {config.seed}, generation 0"
    agent_type = get_agent_type(config.agent_type)
    walked_with = {a: run_critics[a] for a in AGENTS}
    window_steps = int(round(config.options.window_s * config.control_hz))

    def tasks(sets: list[list[int]], seconds: float, disturbances, keep: bool) -> list:
        out = []
        for agent in AGENTS:
            other = AGENTS[1 - AGENTS.index(agent)]
            for genome in populations[agent]:
                for seeds in sets:
                    for s in seeds:
                        out.append(make_rollout_task(
                            config.actor_kind, {agent: genome, other: partners[other]},
                            walked_with, s, seconds, len(out), disturbances=disturbances,
                            keep_transitions=keep))
        return out

    sets = [[derived_seed(config.seed, PURPOSE, stream, k) for k in range(ns.windows)]
            for stream in range(ns.train_generations + 1)]  # the last one scores
    walk_seeds = [[derived_seed(config.seed, PURPOSE, 100, k) for k in range(ns.walks)]]
    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        windows = pool.map(tasks(sets, config.options.window_s, config.window_disturbances_dict(), True))
        walks = pool.map(tasks(walk_seeds, ns.walk_s, None, False))
    population, n_sets, k = len(populations[AGENTS[0]]), len(sets), ns.windows
    simulated = sum(r.steps for r in windows + walks) / config.control_hz
    print(f"{label}: {population} genomes per agent, each with the other's champion; "
          f"{ns.train_generations} training sets and 1 scoring set of {k} windows of "
          f"{config.options.window_s:g} s, {ns.walks} walks of {ns.walk_s:g} s "
          f"({simulated:,.0f} simulated s)")

    per_agent = {}
    for ai, agent in enumerate(AGENTS):
        base = ai * population
        own = [windows[(base + i) * n_sets * k:(base + i + 1) * n_sets * k]
               for i in range(population)]
        training = [[w for i in range(population) for w in own[i][s * k:(s + 1) * k]]
                    for s in range(ns.train_generations)]
        scoring = [own[i][-k:] for i in range(population)]
        truth = np.array([np.mean([r.walk_time_s for r in walks[(base + i) * ns.walks:
                                                                (base + i + 1) * ns.walks]])
                          for i in range(population)])
        frozen = critic_from_dict(walked_with[agent])
        check = max(abs(window_mean_abs(frozen, w, agent, window_steps)
                        - w.agents[agent].mean_abs_r_hat) for s in scoring for w in s)
        print(f"{agent}: offline r̂ against the rollouts' own, max |Δ mean|r̂|| = {check:.1e}")
        if check > 1e-9:
            raise RuntimeError(f"offline r̂ does not reproduce the rollouts ({check})")
        per_agent[agent] = (training, scoring, truth)

    rows = []

    def score_row(agent, critic, gamma, beta, warmup, scoring, truth):
        scores = np.array([1.0 / (np.mean([window_mean_abs(critic, w, agent, window_steps)
                                           for w in s]) + FITNESS_EPSILON) for s in scoring])
        survival = [survival_key(s) for s in scoring]
        key = ranks([(*survival[i], scores[i]) for i in range(len(scores))])
        tied = [i for i, s in enumerate(survival) if s[0] == k]
        rows.append({"agent": agent, "gamma": gamma, "beta": beta, "warmup": warmup,
                     "rho_key": spearman_rho(key, truth),
                     "rho_survival": spearman_rho(ranks(survival), truth),
                     "rho_critic": spearman_rho(scores, truth),
                     "rho_critic_ties": spearman_rho(scores[tied], truth[tied]),
                     "ties": len(tied)})

    for ai, agent in enumerate(AGENTS):
        training, scoring, truth = per_agent[agent]
        if ns.run:
            c = critic_from_dict(run_critics[agent])
            score_row(agent, c, c.gamma, c.beta, "run", scoring, truth)
        for gamma in gammas:
            for beta in betas:
                critic = starting_critic(agent_type, config.seed, ai, gamma, beta)
                learned = 0
                for warmup in warmups:
                    while learned < warmup:
                        learn(critic, training[learned], agent)
                        learned += 1
                    if warmup == 0 and beta != betas[0]:
                        continue  # an untrained critic does not depend on β
                    score_row(agent, critic, gamma, beta if warmup else float("nan"),
                              warmup, scoring, truth)
    table = pd.DataFrame(rows)
    pd.set_option("display.width", 160)
    print(table.round(2).to_string(index=False))
    both = (table.groupby(["gamma", "beta", "warmup"], dropna=False)
            [["rho_key", "rho_critic", "rho_critic_ties"]].mean().round(2))
    print("mean over the two agents:")
    print(both.sort_values("rho_key", ascending=False).to_string())
    print(f"paper's setting (γ {GAMMA}, β {BETA}):")
    print(both.loc[(GAMMA, BETA)].to_string())
    if ns.out:
        table.to_csv(ns.out, index=False)
    return table


if __name__ == "__main__":
    main()
