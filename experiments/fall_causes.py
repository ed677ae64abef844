"""What the held-out falls follow: the push before each fall, and the slope it pushed along.

For every fall in a folder's ``held_out.csv`` (a run's champion, a replay folder such as
``start_walks.py`` writes, or with ``--law`` the linear law (3, 1) on the run's held-out
seeds, read from its reference cache) it resets the run's env with the walk's seed, the
env's own draw of that episode's disturbances, and reads the last push before the fall:
how long before the fall it came (s), its impulse (N·s) and direction (degrees, 0 = forward,
90 = left), and its lateral impulse toward the downhill side of the ground's roll slope
(N·s; negative when the push is uphill). A fall counts as *after a downhill side push* when
such a push of at least ``--lateral`` N·s came within ``--within`` s before it.

The base rate beside it is the share of all pushes in the walked seconds of every walk
(falls and walks alike) that are such pushes: how often the task offers the cause at all.

    python experiments/fall_causes.py results/balance/law-odd-floor-gafrl-b-seed2 --law
    python experiments/fall_causes.py results/balance/start-law-odd-seed0 \\
        results/balance/law-odd-floor-gafrl-c-seed0 --list
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from biped_marl.workers.reporting.balance_targets import law_rows
from biped_marl.workers.pool.envs import env_config_from_dict
from biped_marl.workers.training.run_folder import RunFolderError, load_run


def episode_pushes(env, seed: int) -> tuple[list[dict], float]:
    """The pushes the env draws for ``seed`` and its ground's roll slope (degrees)."""
    env.reset(seed=int(seed))
    gravity_y = env.episode.gravity_m_s2()[1]
    downhill = math.copysign(1.0, gravity_y) if gravity_y else 0.0
    pushes = []
    for p in env.episode.pushes:
        impulse_x, impulse_y = p.force_x_n * p.duration_s, p.force_y_n * p.duration_s
        pushes.append({"start_s": p.start_s, "impulse_ns": math.hypot(impulse_x, impulse_y),
                       "direction_deg": math.degrees(math.atan2(impulse_y, impulse_x)),
                       "downhill_lateral_ns": impulse_y * downhill})
    return pushes, env.episode.slope_roll_deg


def fall_rows(env, walks: pd.DataFrame, within_s: float, lateral_ns: float
              ) -> tuple[list[dict], int, int]:
    """One row per fall of ``walks`` (indexed by seed, with ``fell`` and ``walk_time_s``),
    and the counts of downhill side pushes and of all pushes in the walked seconds."""
    rows, causes, pushes_walked = [], 0, 0
    for seed, walk in walks.iterrows():
        pushes, roll_deg = episode_pushes(env, seed)
        walked = [p for p in pushes if p["start_s"] < walk["walk_time_s"]]
        pushes_walked += len(walked)
        causes += sum(p["downhill_lateral_ns"] >= lateral_ns for p in walked)
        if bool(walk["fell"]):
            rows.append(fall_row(int(seed), float(walk["walk_time_s"]), walked[-1:], roll_deg,
                                 within_s, lateral_ns))
    return rows, causes, pushes_walked


def fall_row(seed: int, fall_s: float, last: list[dict], roll_deg: float, within_s: float,
             lateral_ns: float) -> dict:
    """One fall and the push before it (``last``: that push, or none before the fall)."""
    row = {"seed": seed, "fall_s": round(fall_s, 2), "push_before_s": None, "impulse_ns": None,
           "direction_deg": None, "downhill_lateral_ns": None,
           "roll_slope_deg": round(roll_deg, 2), "downhill_side_push": False}
    if last:
        push = last[0]
        gap = fall_s - push["start_s"]
        row.update(push_before_s=round(gap, 2), impulse_ns=round(push["impulse_ns"], 2),
                   direction_deg=round(push["direction_deg"]),
                   downhill_lateral_ns=round(push["downhill_lateral_ns"], 2),
                   downhill_side_push=bool(gap <= within_s
                                           and push["downhill_lateral_ns"] >= lateral_ns))
    return row


def sources(folders: list[Path], law: bool) -> list[tuple[str, dict, pd.DataFrame]]:
    """(name, the run's env config dict, walks by seed) per folder, and the law's per run
    seed."""
    out, law_seen = [], set()
    for folder in folders:
        try:
            config, _ = load_run(folder)
        except RunFolderError as error:
            raise SystemExit(str(error)) from None
        path = folder / "held_out.csv"
        if not path.exists():
            raise SystemExit(f"{folder}: no held_out.csv (a finished run or replay folder)")
        out.append((folder.name, config.env_config_dict(), pd.read_csv(path).set_index("seed")))
        if law and config.seed not in law_seen:
            rows = law_rows(folder)
            if rows is None:
                raise SystemExit(f"{folder}: its reference cache holds no walks of the law")
            law_seen.add(config.seed)
            out.append((f"law (3, 1), run seed {config.seed}", config.env_config_dict(), rows))
    return out


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", type=Path, nargs="+", help="run or replay folders")
    p.add_argument("--law", action="store_true",
                   help="also the law (3, 1) on each run seed's held-out seeds")
    p.add_argument("--within", type=float, default=3.0,
                   help="a push counts as the fall's cause within this time before it (s)")
    p.add_argument("--lateral", type=float, default=1.0,
                   help="least lateral impulse toward the downhill side (N·s)")
    p.add_argument("--list", action="store_true", help="print every fall")
    ns = p.parse_args(argv)
    if ns.within <= 0 or ns.lateral <= 0:
        raise SystemExit(f"--within and --lateral must be > 0, got {ns.within}, {ns.lateral}")
    from biped_marl.env import BipedWalkEnv

    summary, falls = [], []
    for name, env_config, walks in sources(ns.folders, ns.law):
        env = BipedWalkEnv(env_config_from_dict(env_config))
        try:
            rows, causes, pushes = fall_rows(env, walks, ns.within, ns.lateral)
        finally:
            env.close()
        falls += rows
        if ns.list and rows:
            print(f"{name}:\n{pd.DataFrame(rows).to_string(index=False)}")
        summary.append({"walks": name, "seeds": len(walks), "falls": len(rows),
                        "after_downhill_side_push": sum(r["downhill_side_push"] for r in rows),
                        "share_of_pushes_walked": round(causes / pushes, 3) if pushes else None})
    table = pd.DataFrame(summary)
    print(f"falls within {ns.within:g} s of a push with ≥ {ns.lateral:g} N·s lateral impulse "
          f"toward the downhill side (base rate: the share of the walked pushes that are such):")
    print(table.to_string(index=False))
    if len(table) > 1 and falls:
        print(pooled_line(pd.DataFrame(falls), len(table)))
    return table


def pooled_line(falls: pd.DataFrame, sets: int) -> str:
    """The falls of all walk sets together: how many follow a downhill side push, how long
    after it, and how many distinct seeds they fall on."""
    counted = falls[falls["downhill_side_push"]]
    line = (f"pooled over {sets} walk sets: {len(falls)} falls on {falls['seed'].nunique()} "
            f"distinct seeds, {len(counted)} ({100 * len(counted) / len(falls):.0f} %) after a "
            f"downhill side push")
    if len(counted):
        line += (f", {counted['push_before_s'].min():.1f}–{counted['push_before_s'].max():.1f} s "
                 f"after a push of {counted['impulse_ns'].min():.2f}–"
                 f"{counted['impulse_ns'].max():.2f} N·s")
    return line


if __name__ == "__main__":
    main()
