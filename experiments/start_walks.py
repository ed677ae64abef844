"""A run's start pair walked on the run's held-out seeds: does the champion walk less than
where its search began?

``--champion-floor start`` keeps the start pair's record on the M validation seeds; this
measures the same question on the 50 held-out seeds. The start pair is the start genome of
the run's ``--start`` on both agents, decoded as the run's actors are (``--fuzzy-surface``).
``--start`` walks another start on the same seeds; ``--agents agent_y`` walks the champion
with only that agent's genome replaced by the start's (which plane loses the walks?). It
writes a folder that ``experiments/paired_quality.py`` reads beside the run (the run's
``config.json``, the start's ``policy.json`` and ``held_out.csv``) and prints the walks of
the start, the champion and the linear law (3, 1) on the same seeds, with the champion's
discordant seeds against the start and the exact McNemar p-value. The start depends on the
actor and ``--start`` only, so runs of one run seed share it.

    python experiments/start_walks.py results/balance/law-odd-floor-gafrl-b-seed2 \\
        --out results/balance/start-law-odd-seed2
    python experiments/paired_quality.py results/balance/start-law-odd-seed2 \\
        results/balance/law-odd-floor-gafrl-b-seed2 results/balance/law-odd-floor-gafrl-c-seed2
    python experiments/start_walks.py --table \\
        results/balance/law-odd-floor-gafrl-c-seed0=results/balance/start-law-odd-seed0 ...

``--table`` walks nothing: it reads RUN=START pairs and pools their discordant seeds per agent
type and over all rows. Runs of one run seed walk the same held-out seeds, so their
discordant seeds are not independent pairs: a pool in which a run seed repeats is summed
but not tested.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from biped_marl.agents.agent_types import get_agent_type, start_genome
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.reporting.balance_targets import law_rows
from biped_marl.workers.evaluation.controllers import load_policy
from biped_marl.workers.evaluation.held_out import evaluate_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.run_folder import RunFolderError, load_run
from biped_marl.workers.evaluation.statistics import discordant, mcnemar_exact


def start_policy(run: Path, start: str | None = None, agents: tuple[str, ...] = AGENTS
                 ) -> dict:
    """The run's champion policy with the genomes of ``agents`` (default both) replaced by
    the start genome of ``start`` (default: the run's ``--start``). ValueError for a run
    whose actors have no start genome (NN actors start at random), an unknown start or
    agent."""
    unknown = sorted(set(agents) - set(AGENTS))
    if unknown or not agents:
        raise ValueError(f"agents must be some of {AGENTS}, got {list(agents)!r}")
    config, _ = load_run(run)
    actor = get_agent_type(config.agent_type).actor
    if config.protocol != "robust" or actor not in ("fuzzy", "linear"):
        raise ValueError(f"{run}: a start pair needs a robust run of a fuzzy or linear actor, "
                         f"got {config.agent_type!r} under --protocol {config.protocol}")
    policy = load_policy(run / "policy.json")
    genome = start_genome(actor, config.start if start is None else start)
    return {**policy, "agents": {a: {**policy["agents"][a], "genome": genome.copy()}
                                 if a in agents else policy["agents"][a] for a in AGENTS}}


def compare(run: Path, start: pd.Series) -> dict:
    """One row: the walks of the start (``start``: success by seed), the champion and the
    law on the start's seeds, and the champion's discordant seeds against the start."""
    champion = pd.read_csv(run / "held_out.csv").set_index("seed")["success"].astype(bool)
    champion = champion[start.index]  # the held-out seeds are a prefix-stable sequence
    law = law_rows(run)
    law = None if law is None else law["success"].astype(bool)[start.index]
    only_champion, only_start = discordant(champion.tolist(), start.tolist())
    config, _ = load_run(run)
    return {"run": run.name, "agent": config.agent_type, "run_seed": config.seed,
            "seeds": len(start), "start": int(start.sum()),
            "champion": int(champion.sum()), "law": None if law is None else int(law.sum()),
            "champion_only": only_champion, "start_only": only_start,
            "mcnemar_p": round(mcnemar_exact(only_champion, only_start), 3)}


def read_pairs(pairs: list[str]) -> list[dict]:
    """Rows of RUN=START pairs, START a folder this script wrote for RUN's run seed."""
    rows = []
    for pair in pairs:
        run, sep, folder = pair.partition("=")
        if not sep:
            raise SystemExit(f"--table takes RUN=START pairs, got {pair!r}")
        run, folder = Path(run), Path(folder)
        try:
            seed, walked = load_run(run)[0].seed, load_run(folder)[0].seed
        except RunFolderError as error:
            raise SystemExit(str(error)) from None
        if seed != walked:
            raise SystemExit(f"{folder} holds walks of run seed {walked}, {run} is run seed "
                             f"{seed}: not the same held-out seeds")
        start = pd.read_csv(folder / "held_out.csv").set_index("seed")["success"]
        rows.append(compare(run, start.astype(bool)))
    return rows


def pooled_line(rows: pd.DataFrame, what: str, test: bool = True) -> str:
    """The rows' walks and discordant seeds summed, with the exact McNemar p-value when the
    rows' seeds are independent pairs (``test``)."""
    champion_only, start_only = int(rows["champion_only"].sum()), int(rows["start_only"].sum())
    line = (f"pooled over {what}: champion {rows['champion'].sum()}, start "
            f"{rows['start'].sum()}; seeds only the champion walks {champion_only}, only the "
            f"start {start_only}")
    if test:
        return f"{line}, McNemar p = {mcnemar_exact(champion_only, start_only):.3f}"
    return f"{line} (no McNemar p: runs of one run seed walk the same held-out seeds)"


def print_pooled(table: pd.DataFrame) -> None:
    """Pool the rows per agent type (whose runs have distinct run seeds, so their seeds are
    independent pairs) and over all rows, testing the latter only if no run seed repeats."""
    for agent, rows in table.groupby("agent", sort=False):
        if len(rows) > 1:
            print(pooled_line(rows, f"the {len(rows)} runs of {agent}",
                              rows["run_seed"].is_unique))
    print(pooled_line(table, f"{len(table)} runs", table["run_seed"].is_unique))


def walk(ns: argparse.Namespace) -> dict:
    """Walk the run's start pair (module doc) and write the folder; return its row."""
    if ns.out is None or ns.out.exists():
        raise SystemExit(f"--out {ns.out} exists or is missing; give a new folder")
    try:
        config, _ = load_run(ns.run)
        policy = start_policy(ns.run, ns.start, tuple(ns.agents))
    except (RunFolderError, ValueError) as error:
        raise SystemExit(str(error)) from None
    count = config.held_out_seeds if ns.seeds is None else ns.seeds
    if not 1 <= count <= config.held_out_seeds:
        raise SystemExit(f"--seeds must lie in 1..{config.held_out_seeds} (the run's held-out "
                         f"seeds), got {count}")
    with WorkerPool(config.env_config_dict(), workers=ns.workers) as pool:
        rows = evaluate_policy(pool, policy, config.seed, count, config.max_walk_time_s)
    what = f"the start pair of --start {ns.start or config.start}"
    if tuple(ns.agents) != AGENTS:
        what = (f"the champion with {' and '.join(ns.agents)} replaced by the start of "
                f"--start {ns.start or config.start}")
    artifacts.write_replay(ns.out, ns.run, policy, rows, what)
    print(f"{what}, {ns.run} -> {ns.out}")
    return compare(ns.run, pd.DataFrame(rows).set_index("seed")["success"].astype(bool))


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, nargs="?", help="a finished robust run folder to walk")
    p.add_argument("--out", type=Path, help="the folder to write (new)")
    p.add_argument("--workers", type=int, default=2, help="Ray workers (default 2)")
    p.add_argument("--start", default=None,
                   help="walk this search start instead of the run's (agent_types.STARTS)")
    p.add_argument("--agents", nargs="+", default=list(AGENTS), choices=AGENTS,
                   help="replace only these agents' genomes by the start's, keeping the "
                        "champion's others (default: both, the start pair)")
    p.add_argument("--seeds", type=int, default=None,
                   help="walk only the first N of the run's held-out seeds (default: all)")
    p.add_argument("--table", nargs="+", metavar="RUN=START",
                   help="walk nothing: compare runs with start folders written before, and "
                        "pool their discordant seeds")
    ns = p.parse_args(argv)
    if (ns.run is None) == (ns.table is None):
        raise SystemExit("give a run folder to walk, or --table RUN=START pairs")
    table = pd.DataFrame(read_pairs(ns.table) if ns.table else [walk(ns)])
    print(table.to_string(index=False))
    if len(table) > 1:
        print_pooled(table)
    return table


if __name__ == "__main__":
    main()
