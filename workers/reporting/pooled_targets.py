"""The balance targets of a learner, pooled over its run seeds, against the law (3, 1).

Each run's champion and the law walk the run's held-out seeds; pooled over the runs:

- **walks**: at least the law's pooled count minus ``walks_slack``, and not worse by the exact
  McNemar test on every (run, seed) pair (p ≥ ``mcnemar_alpha``);
- **chatter**: the pooled share at most the law's + ``chatter_slack``, per plane;
- **RMS ZMP error**: pooled over every step, at most the law's + ``rms_slack_m``, per plane;
- **J50**: the mean over the runs of each champion's J50 at least the law's − ``j50_slack_ns``
  in every direction (push grids of ``benchmarks/push_recovery.py``, where run).

Each figure comes with the 95 % interval of its paired difference from the law: the held-out
seeds resampled with replacement within each run (a stratified bootstrap), champion and law
alike, for walks, chatter and RMS; the grids' scenarios for J50, the same draws for every run.
A figure is *beyond the law* when that interval lies wholly on the better side of zero.

    python -m biped_marl.workers.reporting.pooled_targets results/paper/robust/gafrl-c-seed{0,1,2,3,4}
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped_marl.workers.reporting.balance_targets import PUSH_DIRECTIONS, law_rows, paired_j50_draws, read_j50
from biped_marl.workers.evaluation.statistics import discordant, mcnemar_exact

RESAMPLES = 2000
"""Bootstrap resamples of the held-out seeds."""
POOLED_SEED = 20261224
"""Seed of the pooled bootstrap's generator (a report's own stream)."""
PLANES = ("x", "y")


@dataclass(frozen=True)
class PooledTargets:
    """The thresholds of the pooled targets over run seeds, each against the law (3, 1)."""

    walks_slack: int = 8
    """How many fewer pooled walks than the law's are allowed."""
    mcnemar_alpha: float = 0.05
    """Walks are 'not worse' when the pooled McNemar p-value is at least this."""
    chatter_slack: float = 0.02
    """How far above the law's pooled chatter share a champion's may lie, per plane."""
    rms_slack_m: float = 0.002
    """How far above the law's pooled RMS ZMP error a champion's may lie, per plane (m)."""
    j50_slack_ns: float = 0.5
    """How far below the law's J50 the runs' mean J50 may lie, per direction (N·s)."""


def _walks(run: Path):
    import pandas as pd

    champion = pd.read_csv(Path(run) / "held_out.csv").set_index("seed")
    law = law_rows(Path(run))
    if law is None or not law.index.equals(champion.index):
        raise ValueError(f"{run}: its reference cache holds no linear-law walks on its "
                         f"held-out seeds")
    return champion, law


def _pooled(frames: list, picks: list) -> dict:
    """Pooled walk rate, chatter share and RMS error (m) of the rows ``picks`` of each run."""
    steps = np.concatenate([f["steps"].to_numpy(float)[k] for f, k in zip(frames, picks)])
    out = {"walks": float(np.concatenate([f["success"].to_numpy(bool)[k]
                                          for f, k in zip(frames, picks)]).mean())}
    for plane in PLANES:
        chatter = np.concatenate([f[f"chatter_{plane}_share"].to_numpy(float)[k]
                                  for f, k in zip(frames, picks)])
        rms = np.concatenate([f[f"zmp_rms_{plane}_m"].to_numpy(float)[k]
                              for f, k in zip(frames, picks)])
        out[f"chatter_{plane}"] = float((chatter * steps).sum() / steps.sum())
        out[f"rms_{plane}_m"] = float(np.sqrt((rms * rms * steps).sum() / steps.sum()))
    return out


def paired_differences(champions: list, laws: list, rng: np.random.Generator,
                       resamples: int = RESAMPLES) -> dict:
    """Champion minus law per pooled figure: (difference, low, high), the held-out seeds of
    each run resampled with replacement, the same seeds for both."""
    everything = [np.arange(len(f)) for f in champions]
    point_c, point_l = _pooled(champions, everything), _pooled(laws, everything)
    draws = {k: [] for k in point_c}
    for _ in range(resamples):
        picks = [rng.integers(0, len(f), len(f)) for f in champions]
        c, l_ = _pooled(champions, picks), _pooled(laws, picks)
        for k in draws:
            draws[k].append(c[k] - l_[k])
    return {k: (point_c[k] - point_l[k], *(float(q) for q in np.quantile(draws[k],
                                                                       [0.025, 0.975])))
            for k in draws}


def _grid(push_roots, run: Path) -> Path:
    """The push grid of a run: ``<root>/<run folder name>`` in the first of ``push_roots``
    (one folder or several) that holds it."""
    roots = [push_roots] if isinstance(push_roots, (str, Path)) else list(push_roots)
    found = [Path(r) / Path(run).name for r in roots
             if (Path(r) / Path(run).name / "push_recovery_j50.csv").exists()]
    return found[0] if found else Path(roots[0]) / Path(run).name


def _j50(runs: list[Path], push_root, law_push: Path) -> dict | None:
    """Per direction: the runs' mean J50, the law's, and the mean paired difference with a
    95 % interval (the same scenario draws for every run); None unless every run has a grid."""
    grids = [_grid(push_root, r) for r in runs]
    law = read_j50(law_push)
    if law is None or any(read_j50(g) is None for g in grids):
        return None
    per_run = [paired_j50_draws(g, law_push) for g in grids]
    if any(d is None for d in per_run):
        return None
    out = {}
    for d in PUSH_DIRECTIONS:
        mean_j50 = float(np.mean([read_j50(g)[d] for g in grids]))
        diff = float(np.mean([r[d][0] for r in per_run]))
        boot = np.mean([r[d][1] for r in per_run], axis=0)
        finite = boot[np.isfinite(boot)]
        low, high = (np.quantile(finite, [0.025, 0.975]) if finite.size
                     else (np.nan, np.nan))
        out[d] = {"j50_ns": mean_j50, "law_j50_ns": law[d], "difference_ns": diff,
                  "low_ns": float(low), "high_ns": float(high)}
    return out


def score_learner(runs: list[Path], push_root, law_push: Path,
                  targets: PooledTargets = PooledTargets()) -> dict:
    """The pooled figures, paired differences and verdicts of one learner's runs."""
    pairs = [_walks(r) for r in runs]
    champions, laws = [p[0] for p in pairs], [p[1] for p in pairs]
    walks = int(sum(c["success"].sum() for c in champions))
    law_walks = int(sum(l_["success"].sum() for l_ in laws))
    only_c, only_l = discordant(
        [bool(v) for c in champions for v in c["success"]],
        [bool(v) for l_ in laws for v in l_["success"]])
    p = mcnemar_exact(only_l, only_c)
    rng = np.random.default_rng(np.random.SeedSequence(POOLED_SEED))
    diffs = paired_differences(champions, laws, rng)
    everything = [np.arange(len(f)) for f in champions]
    figures, law_figures = _pooled(champions, everything), _pooled(laws, everything)
    out = {"runs": [Path(r).name for r in runs], "walks": walks, "law_walks": law_walks,
           "seeds": sum(len(c) for c in champions), "only_champion": only_c,
           "only_law": only_l, "mcnemar_p": p, "figures": figures, "law": law_figures,
           "differences": diffs, "j50": _j50(runs, push_root, law_push)}
    worse = only_l > only_c and p < targets.mcnemar_alpha
    out["walks_ok"] = walks >= law_walks - targets.walks_slack and not worse
    out["chatter_ok"] = all(figures[f"chatter_{q}"] <= law_figures[f"chatter_{q}"]
                            + targets.chatter_slack for q in PLANES)
    out["rms_ok"] = all(figures[f"rms_{q}_m"] <= law_figures[f"rms_{q}_m"]
                        + targets.rms_slack_m for q in PLANES)
    out["j50_ok"] = None if out["j50"] is None else all(
        v["j50_ns"] >= v["law_j50_ns"] - targets.j50_slack_ns for v in out["j50"].values())
    out["beyond_the_law"] = [k for k in diffs if k != "walks" and diffs[k][2] < 0.0]
    return out


def _verdict(value) -> str:
    return "not measured" if value is None else ("met" if value else "MISSED")


def report(name: str, scored: dict, targets: PooledTargets = PooledTargets()) -> str:
    """Plain lines of one learner's pooled figures and verdicts."""
    f, law, d = scored["figures"], scored["law"], scored["differences"]
    lines = [f"{name}: {len(scored['runs'])} runs, {scored['seeds']} held-out walks",
             f"  walks {scored['walks']} against the law's {scored['law_walks']} (at least "
             f"{scored['law_walks'] - targets.walks_slack}); McNemar {scored['only_champion']}/"
             f"{scored['only_law']} p = {scored['mcnemar_p']:.2f}; rate difference "
             f"{d['walks'][0]:+.3f} [{d['walks'][1]:+.3f}, {d['walks'][2]:+.3f}]: "
             f"{_verdict(scored['walks_ok'])}"]
    for q, plane in zip(PLANES, ("sagittal", "frontal")):
        c, r = d[f"chatter_{q}"], d[f"rms_{q}_m"]
        lines.append(f"  {plane}: chatter {f[f'chatter_{q}']:.3f} (law {law[f'chatter_{q}']:.3f}, "
                     f"{c[0]:+.3f} [{c[1]:+.3f}, {c[2]:+.3f}]); RMS "
                     f"{100 * f[f'rms_{q}_m']:.2f} cm (law {100 * law[f'rms_{q}_m']:.2f}, "
                     f"{100 * r[0]:+.2f} [{100 * r[1]:+.2f}, {100 * r[2]:+.2f}] cm)")
    lines.append(f"  chatter: {_verdict(scored['chatter_ok'])}; RMS: "
                 f"{_verdict(scored['rms_ok'])}")
    if scored["j50"]:
        parts = [f"{k} {v['j50_ns']:.2f} (law {v['law_j50_ns']:.2f}, {v['difference_ns']:+.2f} "
                 f"[{v['low_ns']:+.2f}, {v['high_ns']:+.2f}])" for k, v in scored["j50"].items()]
        lines.append("  J50 N·s, mean of the runs: " + "; ".join(parts))
    lines.append(f"  J50: {_verdict(scored['j50_ok'])}")
    beyond = scored["beyond_the_law"]
    lines.append("  beyond the law (interval below zero): "
                 + (", ".join(beyond) if beyond else "none"))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    """Score the run folders given as one learner."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="one learner's robust run folders")
    p.add_argument("--push-root", type=Path, nargs="+",
                   default=[Path("results/balance/push"), Path("results/paper/push")],
                   help="folders of the champions' push grids, one per run folder name, "
                        "searched in order")
    p.add_argument("--law-push", type=Path, default=Path("results/balance/push/linear"),
                   help="the linear law's push grid")
    p.add_argument("--name", default=None, help="the learner's name in the report")
    ns = p.parse_args(argv)
    try:
        scored = score_learner(ns.runs, ns.push_root, ns.law_push)
    except (ValueError, OSError) as exc:
        raise SystemExit(str(exc)) from None
    print(report(ns.name or ns.runs[0].name.rsplit("-seed", 1)[0], scored))
    return scored


if __name__ == "__main__":
    main()
