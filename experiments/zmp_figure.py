"""Figs. 13–14 from a run folder: a champion's measured and desired sagittal ZMP.

Draws, for each controller, its sagittal ZMP against the desired ZMP and the support area,
over 10–16 s, as the paper's Figs. 13 (type B) and 14 (type C) do, into
``<out>/zmp_tracking_<name>.png``. It prints each figure's share of control steps whose ZMP
jumps more than 4 cm and its RMS tracking error over the drawn window, so the picture can be
read against the held-out figures.

By default a run folder's trace is its ``zmp_last.csv`` (the final champion's first
validation walk). With ``--held-out K`` each controller (a run folder, ``linear``,
``linear:K1,K2``, ``expert`` or a policy.json) is replayed instead on held-out seed K of the
first run folder's run seed, on that folder's task, so that a champion whose folder keeps no
trace is drawn, and a reference beside it on the same seed
(``zmp_tracking_<name>_run<run seed>_heldout<K>.png``).

    python experiments/zmp_figure.py results/balance/tracking-gafrl-c-seed2 --out results/balance
    python experiments/zmp_figure.py results/balance/law-odd-gafrl-c-seed1 linear --held-out 0
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from biped_marl.workers.reporting.figures import plot_zmp_tracking
from biped_marl.workers.evaluation.quality import CHATTER_JUMP_M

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


def replayed_trace(pool, spec: str, env_config: dict, run_seed: int, index: int,
                   max_time_s: float, path: Path) -> tuple[str, Path]:
    """(label, path): ``spec`` walked by ``pool`` on held-out seed ``index`` of
    ``run_seed`` (``held_out.evaluate_policy``), its per-step trace written to ``path``."""
    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.evaluation.controllers import controller_policy
    from biped_marl.workers.evaluation.held_out import evaluate_policy
    from biped_marl.workers.evaluation.seeds import held_out_seeds

    label, policy = controller_policy(spec, env_config)
    seed = held_out_seeds(run_seed, index + 1)[index]
    (row,) = evaluate_policy(pool, policy, run_seed, 1, max_time_s, record=True, seeds=[seed])
    artifacts.write_trace(path, row["trace"])
    return label, path


def replay_task(first: Path) -> tuple[dict, int]:
    """(env config, run seed) of the first run folder of a replay."""
    policy_json = first / "policy.json"
    config_json = first / "config.json"
    if not policy_json.is_file() or not config_json.is_file():
        raise SystemExit(f"--held-out: the first controller {first} must be a run folder "
                         f"with a policy.json and a config.json (its task and run seed)")
    seed = int(json.loads(config_json.read_text())["config"]["seed"])
    return json.loads(policy_json.read_text())["env"], seed


def draw(trace_csv: Path, out: Path, name: str, title: str) -> Path:
    """One figure from a trace, with its window figures printed."""
    path = plot_zmp_tracking(trace_csv, out / f"zmp_tracking_{name}.png", title, WINDOW_S)
    figures = window_figures(pd.read_csv(trace_csv))
    print(f"{name}: chatter x {figures['chatter_x_share']:.3f}, RMS x "
          f"{100 * figures['zmp_rms_x_m']:.2f} cm over {WINDOW_S[0]:g}–{WINDOW_S[1]:g} s; "
          f"wrote {path}")
    return path


def main(argv: list[str] | None = None) -> list[Path]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="run folders with a zmp_last.csv; with "
                   "--held-out, any controllers, the first a run folder")
    p.add_argument("--out", type=Path, default=Path("results/balance"))
    p.add_argument("--held-out", type=int, default=None,
                   help="replay each controller on this held-out seed index instead")
    p.add_argument("--max-walk-time-s", type=float, default=20.0,
                   help="length of a replayed walk (s; the figure draws 10-16 s)")
    ns = p.parse_args(argv)
    ns.out.mkdir(parents=True, exist_ok=True)
    if ns.held_out is None:
        written = []
        for run in map(Path, ns.runs):
            trace_csv = run / "zmp_last.csv"
            if not trace_csv.exists():
                p.error(f"{trace_csv} is missing: the run folder keeps no champion trace "
                        f"(replay it with --held-out K)")
            agent = json.loads((run / "config.json").read_text())["config"]["agent_type"]
            written.append(draw(trace_csv, ns.out, run.name,
                                f"Sagittal ZMP tracking, {agent} champion ({run.name})"))
        return written
    if ns.held_out < 0:
        p.error(f"--held-out must be a held-out seed index >= 0, got {ns.held_out}")
    if not ns.max_walk_time_s > 0:
        p.error(f"--max-walk-time-s must be a walk length > 0 s, got {ns.max_walk_time_s}")
    from biped_marl.workers.pool.ray_pool import InProcessPool

    env_config, run_seed = replay_task(Path(ns.runs[0]))
    written = []
    with tempfile.TemporaryDirectory() as tmp, InProcessPool(env_config) as pool:
        for k, spec in enumerate(ns.runs):
            try:
                label, trace_csv = replayed_trace(pool, spec, env_config, run_seed,
                                                  ns.held_out, ns.max_walk_time_s,
                                                  Path(tmp) / f"{k}.csv")
            except ValueError as exc:
                p.error(str(exc))
            name = f"{label.replace('/', '_').replace(':', '_').replace(',', '_')}" \
                   f"_run{run_seed}_heldout{ns.held_out}"
            written.append(draw(trace_csv, ns.out, name,
                                f"Sagittal ZMP tracking, {label}, held-out seed {ns.held_out} "
                                f"of run seed {run_seed}"))
    return written


if __name__ == "__main__":
    main()
