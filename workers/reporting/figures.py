"""Figs. 10–14 of the reproduction, from run folders (matplotlib, headless).

The reproduction's layout is ``<out>/<protocol>/<agent>-seed<k>/``. Learning curves are the
median over run seeds with a min–max band. A run that stopped early (at its first success)
keeps its last champion, so its curve is carried forward; on the simulated-seconds axis each
run's step curve is read on a common grid.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import GA_TYPES


def run_folders(out: Path, protocol: str, agent: str) -> list[Path]:
    """The finished run folders of one (protocol, agent), by seed (a run still training
    is left out, as it is of the tables)."""
    base = Path(out) / protocol
    found = [p for p in base.glob(f"{agent}-seed*") if (p / "summary.json").exists()]
    return sorted(found, key=lambda p: int(p.name.rsplit("seed", 1)[1]))


def _curves(folders: list[Path], column: str = "champion_walk_time_s"):
    import pandas as pd

    return [pd.read_csv(f / "generations.csv") for f in folders] if folders else []


def _band_by_iteration(curves, column: str):
    length = max(len(c) for c in curves)
    stacked = np.array([np.r_[c[column].to_numpy(),
                              np.full(length - len(c), c[column].iloc[-1])] for c in curves])
    x = np.arange(1, length + 1)
    return x, np.median(stacked, axis=0), stacked.min(axis=0), stacked.max(axis=0)


def _band_by_sim_seconds(curves, column: str, points: int = 200):
    top = max(c["sim_seconds_total"].iloc[-1] for c in curves)
    grid = np.linspace(0, top, points)
    stacked = []
    for c in curves:
        t, v = c["sim_seconds_total"].to_numpy(), c[column].to_numpy()
        idx = np.searchsorted(t, grid, side="right") - 1
        stacked.append(np.where(idx >= 0, v[np.clip(idx, 0, None)], np.nan))
    stacked = np.array(stacked)
    with warnings.catch_warnings():  # grid points before any run's first row are all NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return (grid, np.nanmedian(stacked, axis=0), np.nanmin(stacked, axis=0),
                np.nanmax(stacked, axis=0))


def _plot_band(ax, band, label: str, style: str = "-") -> None:
    x, median, low, high = band
    line, = ax.plot(x, median, style, label=label)
    ax.fill_between(x, low, high, color=line.get_color(), alpha=0.15)


def plot_figures(out: Path, protocols: tuple[str, ...] = ("paper", "robust")) -> list[Path]:
    """Write every figure whose runs exist; return the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    written = []
    column = "champion_walk_time_s"
    fig, axes = plt.subplots(len(protocols), 2, figsize=(11, 3.6 * len(protocols)),
                             squeeze=False)
    any_curve = False
    for row, protocol in enumerate(protocols):
        for agent in GA_TYPES:
            curves = _curves(run_folders(out, protocol, agent))
            if not curves:
                continue
            any_curve = True
            label = f"{agent} ({len(curves)} seeds)"
            _plot_band(axes[row][0], _band_by_iteration(curves, column), label)
            _plot_band(axes[row][1], _band_by_sim_seconds(curves, column), label)
        axes[row][0].set(xlabel="iteration", ylabel="champion walk (s)",
                         title=f"{protocol}: per iteration (cf. Fig. 11)")
        axes[row][1].set(xlabel="simulated seconds", ylabel="champion walk (s)",
                         title=f"{protocol}: per simulated second")
        for ax in axes[row]:
            ax.axhline(120, color="grey", lw=0.8, ls="--")
            ax.legend(fontsize=7)
    if any_curve:
        fig.suptitle("Learning curves: median over run seeds, min–max band")
        fig.tight_layout()
        written.append(out / "fig11_learning_curves.png")
        fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 4))
    drawn = False
    for protocol, agent, style in (("robust", "gafrl-c", "-"), ("robust", "cmaes-fuzzy", "-."),
                                   ("paper", "gafrl-c", ":"), ("paper", "frl-c", "--")):
        curves = _curves(run_folders(out, protocol, agent))
        if curves:
            drawn = True
            _plot_band(ax, _band_by_sim_seconds(curves, column),
                       f"{agent}, {protocol} ({len(curves)} seeds)", style)
    if drawn:
        ax.set(xlabel="simulated seconds", ylabel="champion walk (s)",
               title="GA against FRL against CMA-ES (cf. Fig. 12)")
        ax.axhline(120, color="grey", lw=0.8, ls="--")
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(out / "fig12_ga_vs_frl_vs_cmaes.png")
        fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    champions = run_folders(out, "robust", "gafrl-c")
    if champions and (champions[0] / "export_final.npz").exists():
        from biped_marl.fuzzy_sets import memberships
        first = np.load(champions[0] / "export_initial.npz")
        last = np.load(champions[0] / "export_final.npz")
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        grid = np.linspace(-11, 11, 441)
        for ax, data, title in ((axes[0], first, "(a) initial"), (axes[1], last, "(b) learned")):
            centres = data["agent_x/actor/output_centres_deg"]
            ax.plot(grid, memberships(grid, centres))
            ax.set(ylabel="membership", title=f"{title}: {np.round(centres, 2).tolist()}")
        axes[1].set(xlabel="θx (degrees)")
        fig.suptitle(f"robust gafrl-c champion ({champions[0].name}), agent_x output MFs "
                     "(cf. Fig. 10)")
        fig.tight_layout()
        written.append(out / "fig10_output_mfs.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)

    for agent, name, label in (("gafrl-b", "fig13_zmp_type_b.png", "type B, crisp feedback"),
                               ("gafrl-c", "fig14_zmp_type_c.png", "type C, fuzzy feedback")):
        traced = [f for f in run_folders(out, "robust", agent) if (f / "zmp_last.csv").exists()]
        if not traced:  # the curated tree keeps a trace of one run seed per type
            continue
        written.append(plot_zmp_tracking(
            traced[0] / "zmp_last.csv", out / name,
            f"Sagittal ZMP tracking, robust {label} champion ({traced[0].name})"))
    return written


def plot_zmp_tracking(trace_csv: Path, path: Path, title: str,
                      window_s: tuple[float, float] = (10.0, 16.0)) -> Path:
    """The measured and desired sagittal ZMP (m) of a champion's trace over ``window_s``
    (s), with the support area; the whole trace if the walk ended before the window."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    trace = pd.read_csv(trace_csv)
    window = trace[(trace["time_s"] >= window_s[0]) & (trace["time_s"] <= window_s[1])]
    if window.empty:
        window = trace
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(window["time_s"], window["zmp_x_m"], label="measured ZMP")
    ax.plot(window["time_s"], window["desired_x_m"], label="desired ZMP")
    ax.fill_between(window["time_s"], window["support_x_min_m"], window["support_x_max_m"],
                    color="grey", alpha=0.2, label="support area S_x")
    ax.set(xlabel="time (s)", ylabel="x (m)", title=title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_learning_curve(run_folder: Path, path: Path) -> Path:
    """One run's learning curve. With a curve.csv (``workers.training.curve``): the share of the
    curve's held-out seeds its champion walks 120 s at each point, with Wilson 95 %
    intervals, and the expert and the law (3, 1) on the same seeds as flat lines. Without
    one: its champion's validation seeds walked 120 s (robust) or its champion's walk
    (paper), per simulated second."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from biped_marl.workers.training.curve import CURVE_FILE

    run_folder = Path(run_folder)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    if (run_folder / CURVE_FILE).exists():
        _held_out_curve(ax, run_folder, pd.read_csv(run_folder / CURVE_FILE))
    else:
        rows = pd.read_csv(run_folder / "generations.csv")
        if "validation_successes" in rows:
            ax.step(rows["sim_seconds_total"], rows["validation_successes"], where="post",
                    marker="o", label="champion")
            ax.set(ylabel="validation seeds walked 120 s",
                   ylim=(0, rows["validation_seeds"].max() + 0.5))
        else:
            ax.plot(rows["sim_seconds_total"], rows["champion_walk_time_s"], marker="o",
                    label="champion")
            ax.set(ylabel="champion walk (s)")
    ax.set(xlabel="simulated seconds of training", title=f"Learning curve ({run_folder.name})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _held_out_curve(ax, run_folder: Path, curve) -> None:
    """The champion's held-out walk rate at each curve point, and the references' rates on
    the same seeds (read from the run's held-out summary when it walked exactly those)."""
    import json

    from biped_marl.workers.evaluation.statistics import wilson_interval

    rate = curve["successes"] / curve["seeds"]
    bounds = [wilson_interval(int(k), int(n)) for k, n in zip(curve["successes"],
                                                               curve["seeds"])]
    ax.fill_between(curve["sim_seconds"], [b[0] for b in bounds], [b[1] for b in bounds],
                    alpha=0.2, step="post")
    ax.step(curve["sim_seconds"], rate, where="post", marker="o", label="champion")
    summary = run_folder / "summary.json"
    if summary.exists():
        for row in json.loads(summary.read_text())["held_out"]:
            if row["controller"] != "champion" and row["seeds"] == int(curve["seeds"].iloc[-1]):
                ax.axhline(row["successes"] / row["seeds"], ls="--", lw=1,
                           color="grey" if row["controller"] == "expert" else "black",
                           label=f"{row['controller']} (same seeds)")
    ax.set(ylabel=f"held-out walk rate ({int(curve['seeds'].iloc[-1])} seeds)", ylim=(0, 1.02))
