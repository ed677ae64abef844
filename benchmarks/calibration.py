"""Task calibration: do the default task's agents have work to do? (docs/calibration.md)

Prints, over 10 held-out seeds, the walk time (median, min, max) and the success count of
1. zero corrections, 2. the equal-gain linear law θ = −6.6·(obs0 + obs1) (≈ Table 3 with its
initial MFs), 3. the best linear law θ = −k1·obs0 − k2·obs1 from a grid search on training
seeds only (most successes, then the longest median walk, then the smallest mean normalised
ZMP error). Both agents use the same law. Run: ``python benchmarks/calibration.py``.
"""

from __future__ import annotations

import argparse
import itertools
from multiprocessing import Pool

import numpy as np

from biped_marl.env import BipedWalkEnv

TRAINING_SEEDS = tuple(range(1000, 1006))
"""Seeds the grid search may see."""
HELD_OUT_SEEDS = tuple(range(10))
"""Seeds the table reports."""
GRID_K1 = (1.5, 3.0, 4.5)
"""Grid of the gain on the normalised ZMP error (degrees per unit)."""
GRID_K2 = (0.0, 1.0, 2.0)
"""Grid of the gain on the normalised ZMP error rate (degrees per unit)."""


def walk(args) -> tuple[float, bool, float]:
    """One walk with θ = −k1·obs0 − k2·obs1 for both agents.

    Returns (walk time s, success, mean |normalised ZMP error| over both agents).
    """
    k1, k2, seed, max_time = args
    env = BipedWalkEnv(max_walk_time_s=max_time)
    obs, _ = env.reset(seed=seed)
    info, error_sum, steps = {}, 0.0, 0
    while env.agents:
        actions = {a: np.array([-k1 * obs[a][0] - k2 * obs[a][1]], np.float32)
                   for a in env.agents}
        obs, _, _, _, info = env.step(actions)
        error_sum += abs(float(obs["agent_x"][0])) + abs(float(obs["agent_y"][0]))
        steps += 1
    env.close()
    return (info["agent_x"]["walk_time_s"], bool(info["agent_x"]["success"]),
            error_sum / max(2 * steps, 1))


def row(pool: Pool, name: str, k1: float, k2: float, seeds, max_time: float) -> dict:
    """Walk every seed with one law and summarise."""
    results = pool.map(walk, [(k1, k2, s, max_time) for s in seeds])
    times = np.array([t for t, _, _ in results])
    return {"controller": name, "k1": k1, "k2": k2, "median_s": float(np.median(times)),
            "min_s": float(times.min()), "max_s": float(times.max()),
            "successes": int(sum(ok for _, ok, _ in results)), "seeds": len(seeds),
            "zmp_error": float(np.mean([e for _, _, e in results]))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-walk-time-s", type=float, default=120.0)
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args()
    import pandas as pd

    with Pool(args.processes) as pool:
        search = []
        for k1, k2 in itertools.product(GRID_K1, GRID_K2):
            r = row(pool, "grid", k1, k2, TRAINING_SEEDS, args.max_walk_time_s)
            search.append(r)
            print(f"grid k1={k1:4.1f} k2={k2:3.1f}: training successes {r['successes']}/"
                  f"{r['seeds']}, median {r['median_s']:.1f} s, mean |ZMP error| "
                  f"{r['zmp_error']:.3f}", flush=True)
        # most training successes, then longest median walk, then the best ZMP tracking
        best = max(search, key=lambda r: (r["successes"], r["median_s"], -r["zmp_error"]))
        rows = [row(pool, "1. zero corrections", 0.0, 0.0, HELD_OUT_SEEDS, args.max_walk_time_s),
                row(pool, "2. equal-gain linear, 6.6", 6.6, 6.6, HELD_OUT_SEEDS,
                    args.max_walk_time_s),
                row(pool, "3. best linear (grid)", best["k1"], best["k2"], HELD_OUT_SEEDS,
                    args.max_walk_time_s)]
    table = pd.DataFrame(rows).set_index("controller")
    print(f"\nDefault task, {len(HELD_OUT_SEEDS)} held-out seeds, max walk "
          f"{args.max_walk_time_s:.0f} s:")
    print(table.to_string(float_format=lambda v: f"{v:.1f}"))


if __name__ == "__main__":
    main()
