"""Did the critic change what the GA kept? Two runs that differ only in their critic.

gafrl-a and gafrl-b share the actor (Table 3), the GA, its seeds and the windows; only the
critic differs (3-layer NN against the fuzzy critic of Table 4), and gafrl-b and gafrl-c differ
only in the critic's reinforcement (crisp against fuzzy). Under the robust ranking the critic
only breaks ties between genomes alike in every earlier key. This instrument prints the first
generation at which the two runs' ``generations.csv`` part (the fitness columns aside: they
are the critics' own scores) and compares the final populations (genome by genome, per
agent) and champions: where they are identical, the critic never decided a selection that
lasted in that agent's GA.

    python experiments/critic_influence.py results/paper/robust/gafrl-a-seed0 \\
        results/paper/robust/gafrl-b-seed0
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from biped_marl.env import AGENTS
from biped_marl.workers.training.run_folder import load_run


def final_state(run: Path) -> dict:
    """The GA populations and the champion of a run's last checkpoint."""
    _, state = load_run(run, need_state=True)
    return {"generation": state["generation"],
            "population": {a: np.asarray(state["ga"][a]["population"]) for a in AGENTS},
            "champion": {a: np.asarray(state["champion"][a]) for a in AGENTS}}


def parting_generation(first: Path, second: Path) -> int | None:
    """The first generation whose ``generations.csv`` row differs between the two runs in
    any column but the fitness values (which are the critics' own scores); None when the
    rows they share agree."""
    import pandas as pd

    one, two = (pd.read_csv(Path(run) / "generations.csv") for run in (first, second))
    rows = min(len(one), len(two))
    columns = [c for c in one.columns if c in two.columns and "fitness" not in c]
    differs = (one[columns].iloc[:rows] != two[columns].iloc[:rows]).any(axis=1)
    return int(one["generation"].iloc[int(differs.to_numpy().argmax())]) if differs.any() \
        else None


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("first", type=Path)
    p.add_argument("second", type=Path)
    ns = p.parse_args(argv)
    one, two = final_state(ns.first), final_state(ns.second)
    print(f"{ns.first} (generation {one['generation']}) against {ns.second} "
          f"(generation {two['generation']})")
    parted = parting_generation(ns.first, ns.second)
    print("generations.csv: " + (f"the runs part at generation {parted}" if parted else
                                 "the generations they share are alike"))
    for a in AGENTS:
        mine, theirs = one["population"][a], two["population"][a]
        shared = sum(any(np.array_equal(g, h) for h in theirs) for g in mine)
        same_champion = np.array_equal(one["champion"][a], two["champion"][a])
        print(f"{a}: {shared} of {len(mine)} final genomes identical, largest gene "
              f"difference {float(np.abs(mine - theirs).max()):.3g}; champion "
              f"{'identical' if same_champion else 'differs'}")


if __name__ == "__main__":
    main()
