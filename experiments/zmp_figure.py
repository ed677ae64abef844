"""Figs. 13–14 from a run folder: a champion's measured and desired sagittal ZMP.

Draws, for each run folder, the sagittal ZMP of its champion's walk (``zmp_last.csv``: the
final champion's first validation walk) against the desired ZMP and the support area, over
10–16 s, as the paper's Figs. 13 (type B) and 14 (type C) do, into
``<out>/zmp_tracking_<run>.png``. It prints each figure's share of control steps whose ZMP
jumps more than 4 cm and its RMS tracking error over the drawn window, so the picture can be
read against the held-out figures.

    python experiments/zmp_figure.py results/balance/tracking-gafrl-c-seed2 --out results/balance
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.figures import plot_zmp_tracking
from biped_marl.workers.quality import CHATTER_JUMP_M

WINDOW_S = (10.0, 16.0)
"""The drawn window (s), as ``plot_zmp_tracking`` draws it."""


def window_figures(trace: pd.DataFrame) -> dict:
    """Chatter share and RMS sagittal tracking error (m) of the drawn window."""
    w = trace[(trace["time_s"] >= WINDOW_S[0]) & (trace["time_s"] <= WINDOW_S[1])]
    if w.empty:
        w = trace
    jumps = np.abs(np.diff(w["zmp_x_m"].to_numpy()))
    error = w["zmp_x_m"].to_numpy() - w["desired_x_m"].to_numpy()
    return {"chatter_x_share": float(np.mean(jumps > CHATTER_JUMP_M)) if len(jumps) else 0.0,
            "zmp_rms_x_m": float(np.sqrt(np.mean(error ** 2)))}


def main(argv: list[str] | None = None) -> list[Path]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="run folders with a zmp_last.csv")
    p.add_argument("--out", type=Path, default=Path("results/balance"))
    ns = p.parse_args(argv)
    written = []
    for run in ns.runs:
        trace_csv = run / "zmp_last.csv"
        if not trace_csv.exists():
            p.error(f"{trace_csv} is missing: the run folder keeps no champion trace")
        agent = json.loads((run / "config.json").read_text())["config"]["agent_type"]
        ns.out.mkdir(parents=True, exist_ok=True)
        path = plot_zmp_tracking(trace_csv, ns.out / f"zmp_tracking_{run.name}.png",
                                 f"Sagittal ZMP tracking, {agent} champion ({run.name})",
                                 WINDOW_S)
        figures = window_figures(pd.read_csv(trace_csv))
        print(f"{run.name}: chatter x {figures['chatter_x_share']:.3f}, RMS x "
              f"{100 * figures['zmp_rms_x_m']:.2f} cm over {WINDOW_S[0]:g}–{WINDOW_S[1]:g} s; "
              f"wrote {path}")
        written.append(path)
    return written


if __name__ == "__main__":
    main()
