"""The held-out evaluation that ends every run, and the two references walked beside it.

Every run's final champion walks N held-out seeds (120 s each), derived apart from the
training, scenario and validation seeds. The same seeds are walked by two references: the
untrained expert (Table 3 with its initial MFs) and the calibrated linear law (3, 1). Reference
rows are cached per (seed set, env, source fingerprint, package versions): a walk does not depend on the reward, so the
feedback is left out of the key.
"""

from __future__ import annotations

import hashlib
import json
from math import nan
from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.agents.linear_law import local_gains


from biped_marl.workers.evaluation import artifacts, quality
from biped_marl.workers.evaluation.controllers import REFERENCES, reference_policy  # noqa: F401  (re-exported)
from biped_marl.env import AGENTS
from biped_marl.workers.evaluation.quality import QUALITY_COLUMNS
from biped_marl.workers.evaluation.seeds import held_out_seeds
from biped_marl.workers.evaluation.statistics import wilson_interval
from biped_marl.workers.evaluation.tasks import make_rollout_task

def evaluate_policy(pool, policy: dict, run_seed: int, count: int, max_time_s: float,
                    record: bool = False, seeds: list[int] | None = None,
                    figures: tuple[str, ...] = QUALITY_COLUMNS) -> list[dict]:
    """Walk a policy deterministically on ``count`` held-out seeds (or on ``seeds``, when
    given); one row per seed, with the quality ``figures`` (``workers.evaluation.quality``) of each."""
    seeds = held_out_seeds(run_seed, count) if seeds is None else list(seeds)
    genomes = {a: np.asarray(policy["agents"][a]["genome"]) for a in AGENTS}
    results = pool.map([make_rollout_task(policy["actor_kind"], genomes, policy["critics"], s,
                                          max_time_s, k, record, keep_transitions=False)
                        for k, s in enumerate(seeds)], chunk=1)
    control_hz = policy["env"]["control_hz"]
    rows = []
    for s, r in zip(seeds, results):
        rows.append({"seed": s, "walk_time_s": r.walk_time_s, "distance_m": r.distance_m,
                     "planned_distance_m": r.planned_distance_m, "fell": r.fell,
                     "success": r.success, **{c: r.quality[c] for c in figures},
                     "steps": r.steps, "control_hz": control_hz, "trace": r.trace})
    return rows


def summarise(name: str, rows: list[dict], policy: dict) -> dict:
    """One controller's held-out figures: successes with a Wilson interval, walk times, the
    balance quality pooled over every step (``workers.evaluation.quality.pooled``: chatter, RMS ZMP
    tracking error and smoothness per plane) and the local gains at the origin (NaN for a
    policy of more than the paper's two inputs)."""
    successes = sum(bool(r["success"]) for r in rows)
    low, high = wilson_interval(successes, len(rows))
    out = {"controller": name, "successes": successes, "seeds": len(rows),
           "wilson_low": low, "wilson_high": high,
           "median_walk_s": float(np.median([r["walk_time_s"] for r in rows])),
           **quality.pooled(rows)}
    for agent, plane in zip(AGENTS, ("x", "y")):
        actor = actor_from_genome(policy["actor_kind"], policy["agents"][agent]["genome"])
        # a law of the paper's two inputs has gains; a policy of the full observation none
        g1, g2 = local_gains(actor) if getattr(actor, "input_size", 2) == 2 else (nan, nan)
        out[f"gain1_{plane}"], out[f"gain2_{plane}"] = g1, g2
    return out


def _cache_key(name: str, env_config: dict, seeds: list[int], max_time_s: float) -> str:
    env = {k: v for k, v in env_config.items() if k != "feedback"}
    blob = json.dumps({"reference": name, "env": env, "seeds": seeds, "max_time_s": max_time_s,
                       "code": artifacts.code_fingerprint(),
                       "versions": artifacts.package_versions()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _reference_path(name: str, env_config: dict, run_seed: int, count: int,
                    max_time_s: float, cache_dir: Path) -> tuple[list[int], Path]:
    """The held-out seeds and the cache file of a reference's walks on them."""
    seeds = held_out_seeds(run_seed, count)
    key = _cache_key(name, env_config, seeds, max_time_s)
    return seeds, Path(cache_dir) / f"reference_{name}_{key}.csv"


def cached_reference_rows(name: str, env_config: dict, run_seed: int, count: int,
                          max_time_s: float, cache_dir: Path) -> list[dict] | None:
    """A reference's cached held-out rows for this code, or None if not walked yet."""
    import pandas as pd

    seeds, path = _reference_path(name, env_config, run_seed, count, max_time_s, cache_dir)
    if not path.exists():
        return None
    frame = pd.read_csv(path)
    return frame.to_dict("records") if [int(s) for s in frame["seed"]] == seeds else None


def reference_rows(pool, name: str, env_config: dict, run_seed: int, count: int,
                   max_time_s: float, cache_dir: Path) -> list[dict]:
    """A reference's held-out rows, walked once per (seed set, env, code) and cached as CSV
    in ``cache_dir``."""
    import pandas as pd

    cached = cached_reference_rows(name, env_config, run_seed, count, max_time_s, cache_dir)
    if cached is not None:
        return cached
    _, path = _reference_path(name, env_config, run_seed, count, max_time_s, cache_dir)
    rows = evaluate_policy(pool, reference_policy(name, env_config), run_seed, count,
                           max_time_s)
    rows = [{k: v for k, v in r.items() if k != "trace"} for r in rows]
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    artifacts.write_table(path, rows)
    return pd.read_csv(path).to_dict("records")  # the same values, fresh or cached
