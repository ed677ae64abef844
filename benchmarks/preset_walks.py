"""Controllers walked on the same held-out seeds of a task preset: walks with Wilson intervals,
balance quality, and every pair compared by the exact McNemar test.

The question it answers is the issue's "beyond the law" test: on the ``hard`` preset (pushes
of 1–3 N·s), does a trained champion walk more held-out seeds than the linear law the same
search found? Each controller walks ``--seeds`` walks of ``--max-walk-s`` (120 s) on run
seed ``--run-seed``'s held-out seeds (the seeds no training or validation of that run sees),
under ``--disturbances``.

Run: ``python benchmarks/preset_walks.py --controller results/balance/smooth-gafrl-c-seed0-60k
--controller results/balance/smooth-ga-linear-seed0-60k --controller linear --disturbances
hard --seeds 100`` (controllers as in ``push_recovery.py``: ``expert``, ``linear``,
``linear:K1,K2``, a run folder or a policy.json). Writes ``preset_walks.csv`` (one row per
walk), ``preset_walks_summary.csv`` and ``preset_walks_mcnemar.csv`` to ``--out``.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

from biped_marl.tasks import PRESETS
from biped_marl.workers.evaluation import quality
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.evaluation.controllers import by_interface, controller_policy
from biped_marl.workers.evaluation.held_out import evaluate_policy
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.evaluation.statistics import discordant, mcnemar_exact, wilson_interval

MAX_WALK_S = 120.0
"""Default length of each walk (s), as the held-out evaluation's."""


def summary_row(label: str, rows: list[dict]) -> dict:
    """One controller's walks with a Wilson 95 % interval and its pooled quality figures."""
    walks = sum(bool(r["success"]) for r in rows)
    low, high = wilson_interval(walks, len(rows))
    return {"controller": label, "walks": walks, "seeds": len(rows), "wilson_low": low,
            "wilson_high": high, **quality.pooled(rows)}


def mcnemar_rows(walked: dict) -> list[dict]:
    """Every pair of controllers: the seeds only the first walks, only the second, and the
    exact two-sided McNemar p-value."""
    out = []
    for (a, wa), (b, wb) in itertools.combinations(walked.items(), 2):
        only_a, only_b = discordant(wa, wb)
        out.append({"first": a, "second": b, "only_first": only_a, "only_second": only_b,
                    "p": mcnemar_exact(only_a, only_b)})
    return out


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", action="append", required=True,
                   help="expert, linear, linear:K1,K2, a run folder or a policy.json")
    p.add_argument("--disturbances", default="hard", choices=sorted(PRESETS))
    p.add_argument("--seeds", type=int, default=100, help="held-out seeds walked")
    p.add_argument("--run-seed", type=int, default=0,
                   help="run seed whose held-out seeds are walked")
    p.add_argument("--max-walk-s", type=float, default=MAX_WALK_S,
                   help="length of each walk (s); a walk is a success if it lasts it")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="results/preset_walks")
    ns = p.parse_args(argv)
    if ns.seeds < 1 or ns.workers < 1 or not 0 < ns.max_walk_s <= 600:
        p.error(f"--seeds and --workers must be >= 1 and --max-walk-s in (0, 600] s, got "
                f"{ns.seeds}, {ns.workers} and {ns.max_walk_s}")
    env = TrainConfig(agent_type="gafrl-c", disturbances=ns.disturbances,
                      max_walk_time_s=ns.max_walk_s).env_config_dict()
    try:
        controllers = [controller_policy(spec, env) for spec in ns.controller]
    except ValueError as exc:
        p.error(str(exc))
    import pandas as pd

    walks, summary, walked = [], [], {}
    for interface, group in by_interface(controllers):
        with WorkerPool(interface, workers=ns.workers) as pool:
            for label, policy in group:
                rows = evaluate_policy(pool, policy, ns.run_seed, ns.seeds, ns.max_walk_s)
                rows = [{k: v for k, v in r.items() if k != "trace"} for r in rows]
                walks += [{"controller": label, **r} for r in rows]
                walked[label] = [bool(r["success"]) for r in rows]
                summary.append(summary_row(label, rows))
                s = summary[-1]
                print(f"{label}: walks {s['walks']}/{s['seeds']} [{s['wilson_low']:.2f}, "
                      f"{s['wilson_high']:.2f}]  chatter {s['chatter_x_share']:.2f} / "
                      f"{s['chatter_y_share']:.2f}  RMS {100 * s['zmp_rms_x_m']:.2f} / "
                      f"{100 * s['zmp_rms_y_m']:.2f} cm", flush=True)
    pairs = mcnemar_rows(walked)
    for r in pairs:
        print(f"{r['first']} vs {r['second']}: only the first {r['only_first']}, only the "
              f"second {r['only_second']}, McNemar p = {r['p']:.3f}")
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(walks).to_csv(out / "preset_walks.csv", index=False)
    pd.DataFrame(summary).to_csv(out / "preset_walks_summary.csv", index=False)
    pd.DataFrame(pairs).to_csv(out / "preset_walks_mcnemar.csv", index=False)
    print(f"wrote {out / 'preset_walks.csv'}, {out / 'preset_walks_summary.csv'}, "
          f"{out / 'preset_walks_mcnemar.csv'}")
    return {"summary": summary, "mcnemar": pairs}


if __name__ == "__main__":
    main()
