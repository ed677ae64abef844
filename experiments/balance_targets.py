"""The balance-quality targets, run by run: walks, chatter, RMS tracking error and J50
against the linear law (3, 1) on each run's held-out seeds, and the pooled walks.

Reads each run folder's held-out files and, where it was run, its push grid in
``<push-root>/<run folder name>`` (``benchmarks/push_recovery.py``); the law's grid is
``--law-push``. A verdict is ``yes``, ``no``, or ``-`` when its figures were not measured.

    python experiments/balance_targets.py results/balance/tracking-gafrl-c-seed{0,1,2}
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from biped_marl.workers.reporting.balance_targets import PUSH_DIRECTIONS, Targets, score_runs


def verdict(value) -> str:
    """yes / no / - for a judged, failed or unjudged target."""
    return "-" if value is None else ("yes" if value else "no")


def table(rows: list[dict]) -> pd.DataFrame:
    """The printed table: figures against the law's, then the verdicts."""
    out = []
    for r in rows:
        line = {"run": r["run"], "walks (law)": f"{r['walks']} ({r['law_walks']})",
                "McNemar": f"{r['only_champion']}/{r['only_law']} p={r['mcnemar_p']:.2f}",
                "chatter x/y": f"{r['chatter_x']:.3f}/{r['chatter_y']:.3f}",
                "RMS x/y cm (law)": f"{100 * r['rms_x_m']:.2f}/{100 * r['rms_y_m']:.2f} "
                                    f"({100 * r['law_rms_x_m']:.2f}/{100 * r['law_rms_y_m']:.2f})",
                "J50 f/b/l/r N·s": "/".join(f"{r[f'j50_{d}_ns']:.2f}" for d in PUSH_DIRECTIONS)}
        for key in ("walks_ok", "chatter_ok", "rms_ok", "j50_ok", "all_ok"):
            line[key.removesuffix("_ok")] = verdict(r[key])
        out.append(line)
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> tuple[list[dict], dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="robust run folders")
    p.add_argument("--push-root", type=Path, default=Path("results/balance/push"),
                   help="folder of the champions' push grids, one per run folder name")
    p.add_argument("--law-push", type=Path, default=Path("results/balance/push/linear"),
                   help="the linear law's push grid")
    ns = p.parse_args(argv)
    targets = Targets()
    try:
        rows, pooled = score_runs(ns.runs, ns.push_root, ns.law_push, targets)
    except (ValueError, OSError) as exc:
        raise SystemExit(str(exc)) from None
    pd.set_option("display.width", 250)
    print(table(rows).to_string(index=False))
    law_j50 = "/".join(f"{rows[0][f'law_j50_{d}_ns']:.2f}" for d in PUSH_DIRECTIONS)
    paired = [{"run": r["run"], **{d: "{:+.2f} [{:+.2f}, {:+.2f}]".format(*r["j50_minus_law"][d])
                                   for d in PUSH_DIRECTIONS}}
              for r in rows if r["j50_minus_law"]]
    if paired:
        print("\nJ50 minus the law's (N·s), paired bootstrap 95 % over the grids' scenarios:")
        print(pd.DataFrame(paired).to_string(index=False))
    print(f"law J50 f/b/l/r: {law_j50} N·s; chatter ceiling {targets.chatter_ceiling}, "
          f"J50 tolerance {targets.j50_tolerance_ns} N·s")
    print(f"pooled walks {pooled['walks']} against the law's {pooled['law_walks']} "
          f"(at least {pooled['law_walks'] - targets.pooled_walks_slack}): "
          f"{verdict(pooled['pooled_ok'])}")
    return rows, pooled


if __name__ == "__main__":
    main()
