"""Push recovery: survival against impulse per direction, J50 with bootstrap intervals, and the
capture-point bound.

Each controller walks a grid of single pushes: impulse × direction × gait phase, on held-out
seeds. One push per walk, at ``--push-at-s`` plus a fraction of the gait cycle (the phases);
the walk is watched for ``--watch-s`` after it, and survives if it does not fall. Everything
else of the task (payload, mass mismatch, slope, sensor noise, friction) is drawn from the
seed. Each scenario is also walked without the push (0 N·s), the baseline of its curve.
*J50* is the impulse at which the survival share first drops below one half, interpolated
linearly between grid impulses (0 when even the unpushed walks fail); its 95 % interval
comes from a bootstrap over the (seed, phase) scenarios, the sampling unit of the grid.

The bound: ankle strategy alone, standing, absorbs at most J_max = m·ω·d (Hof et al. 2005),
with m the robot's mass, ω = √(g/z) at its CoM height z and d the half foot (length in x,
width in y). Printed per plane and drawn on the curves. Beside it, the ankle-and-hip bound:
the flywheel model of the capture point (Pratt et al. 2006) with the trunk swung by both
hips within the joints action's ±10° offsets, and within the 40° tilt of a fall
(``workers.evaluation.pushes.hip_strategy_gain``). Only a controller that moves the hips
(``action_mode="joints"``) can pass the ankle's bound.

Run: ``python benchmarks/push_recovery.py --controller linear --controller expert
--controller results/paper/robust/gafrl-c-seed0`` (any of ``expert``, ``linear``,
``linear:K1,K2``, a run folder or a policy.json). Writes ``push_recovery.csv`` (one row per
walk), ``push_recovery_j50.csv`` and ``push_recovery.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped_marl.env import JOINT_OFFSET_LIMIT_DEG
from biped_marl.geometry import DEFAULT_GEOMETRY, GRAVITY_M_S2
from biped_marl.tasks import PRESETS
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.evaluation.controllers import by_interface, controller_policy
from biped_marl.env import AGENTS
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.evaluation.seeds import held_out_seeds
from biped_marl.workers.evaluation.statistics import percentile_censored
from biped_marl.workers.evaluation.tasks import make_rollout_task
from biped_marl.workers.evaluation.pushes import (DIRECTIONS_DEG, capture_point_bound,
                                                 gait_facts, hip_strategy_gain, j50,
                                                 scenario_survival, single_push_ranges)

PUSH_RUN_SEED = 7
"""Run seed whose held-out seeds the grid walks (no training run uses 7)."""
BOOTSTRAP_SEED = 20261215
"""Entropy of the bootstrap's Generator."""


@dataclass(frozen=True)
class PushGrid:
    """The grid every controller walks."""

    impulses_ns: tuple[float, ...] = tuple(0.5 * k for k in range(1, 11))
    """Push impulses (N·s)."""
    phases: int = 6
    """Push times per gait cycle, evenly spaced."""
    seeds: int = 4
    """Held-out seeds (scenarios of the task's other disturbances)."""
    push_at_s: float = 4.0
    """Time of the phase-0 push (s)."""
    watch_s: float = 4.0
    """Time watched after the push (s)."""
    disturbances: str = "default"
    """Task preset of the other disturbances."""

    def push_times_s(self, cycle_s: float) -> list[float]:
        """Push start times (s), one per phase."""
        return [self.push_at_s + cycle_s * k / self.phases for k in range(self.phases)]


def push_ranges(grid: PushGrid, impulse_ns: float, direction_deg: float, at_s: float) -> dict:
    """The task's disturbance ranges with one push of the given size, direction and time."""
    return single_push_ranges(grid.disturbances, impulse_ns, direction_deg, at_s)


def walk_grid(pool, policy: dict, grid: PushGrid, cycle_s: float) -> list[dict]:
    """Every walk of the grid for one controller, one row each."""
    cells, tasks = [], []
    for s, seed in enumerate(held_out_seeds(PUSH_RUN_SEED, grid.seeds)):
        for p, at in enumerate(grid.push_times_s(cycle_s)):
            for name, deg in DIRECTIONS_DEG.items():
                for impulse in (0.0, *grid.impulses_ns):
                    cells.append({"seed_index": s, "seed": seed, "phase": p, "push_at_s": at,
                                  "direction": name, "impulse_ns": impulse})
                    tasks.append(make_rollout_task(
                        policy["actor_kind"],
                        {a: policy["agents"][a]["genome"] for a in AGENTS},
                        policy["critics"], seed, at + grid.watch_s, len(tasks),
                        disturbances=push_ranges(grid, impulse, deg, at),
                        keep_transitions=False))
    results = pool.map(tasks)
    return [{**c, "survived": not r.fell} for c, r in zip(cells, results)]


def j50_table(rows: list[dict], impulses: tuple, resamples: int = 1000) -> list[dict]:
    """J50 per direction with a bootstrap 95 % interval over the (seed, phase) scenarios."""
    import pandas as pd

    frame = pd.DataFrame(rows)
    scenarios = len(scenario_survival(frame, next(iter(DIRECTIONS_DEG)))[1])
    rng = np.random.default_rng(np.random.SeedSequence(BOOTSTRAP_SEED))
    draws = rng.integers(0, scenarios, (resamples, scenarios))
    grid = np.array((0.0, *impulses))
    out = []
    for direction in DIRECTIONS_DEG:
        values = scenario_survival(frame, direction, grid)[2]  # scenarios × impulses
        boot = [j50(grid, values[d].mean(axis=0)) for d in draws]
        low, high = (percentile_censored(boot, q) for q in (2.5, 97.5))  # inf: off the grid
        out.append({"direction": direction, "j50_ns": j50(grid, values.mean(axis=0)),
                    "j50_low_ns": float(low), "j50_high_ns": float(high),
                    **{f"survival_{v:g}": float(s) for v, s in zip(grid, values.mean(axis=0))}})
    return out


def plot(curves: dict, bound: dict, impulses: tuple, path: Path) -> None:
    """Survival against impulse, one panel per direction, the bound marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6), sharey=True)
    for ax, direction in zip(axes, DIRECTIONS_DEG):
        plane = "x" if direction in ("forward", "backward") else "y"
        for label, table in curves.items():
            row = next(r for r in table if r["direction"] == direction)
            ax.plot((0.0, *impulses), [row[f"survival_{v:g}"] for v in (0.0, *impulses)],
                    marker="o",
                    ms=3, label=f"{label} (J50 {row['j50_ns']:.2f})")
        ax.axvline(bound[plane], color="k", ls="--", lw=1)
        ax.text(bound[plane], 1.02, f" m·ω·d = {bound[plane]:.2f}", fontsize=8)
        ax.axhline(0.5, color="grey", lw=0.5)
        ax.set_title(direction, pad=14)
        ax.set_xlabel("push impulse (N·s)")
        ax.legend(fontsize=7, loc="lower left")
    axes[0].set_ylabel("share surviving")
    fig.tight_layout()
    save_palette_png(fig, path)
    plt.close(fig)


def save_palette_png(fig, path: Path, dpi: int = 110) -> None:
    """Write ``fig`` as a 256-colour palette PNG: line plots look the same at about 40 % of
    the size of matplotlib's RGBA file, which keeps the committed push grids small."""
    import io

    from PIL import Image

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    buffer.seek(0)
    with Image.open(buffer) as image:
        image.convert("RGB").quantize(colors=256).save(path, format="PNG", optimize=True)


def hip_bound_text(com_height_m: float, bound: dict) -> str:
    """The ankle-and-hip bound per plane: the trunk swung by both hips' servos within the
    joints action's offsets (±JOINT_OFFSET_LIMIT_DEG), and within the 40° tilt of a fall."""
    servo = DEFAULT_GEOMETRY.limits["hip_pitch"]
    torque, speed = 2 * servo.effort_nm, servo.velocity_rad_s
    parts = []
    for label, angle_deg in (("joints action", JOINT_OFFSET_LIMIT_DEG), ("fall tilt", 40.0)):
        gains = {p: hip_strategy_gain(com_height_m, math.radians(angle_deg), torque, speed, p)
                 for p in ("x", "y")}
        parts.append(f"{label} ±{angle_deg:g}°: sagittal {bound['x'] + gains['x']:.2f} "
                     f"(+{gains['x']:.2f}), frontal {bound['y'] + gains['y']:.2f} "
                     f"(+{gains['y']:.2f})")
    return (f"ankle + hip bound (flywheel model, both hips {torque:g} N·m, {speed:g} rad/s), "
            f"N·s: " + "; ".join(parts))


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", action="append", required=True,
                   help="expert, linear, linear:K1,K2, a run folder or a policy.json")
    p.add_argument("--seeds", type=int, default=PushGrid.seeds)
    p.add_argument("--phases", type=int, default=PushGrid.phases)
    p.add_argument("--impulses", default=",".join(f"{v:g}" for v in PushGrid.impulses_ns),
                   help="comma-separated impulses (N·s)")
    p.add_argument("--disturbances", default="default", choices=sorted(PRESETS))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="results/push_recovery")
    ns = p.parse_args(argv)
    impulses = tuple(float(v) for v in ns.impulses.split(","))
    if ns.seeds < 1 or ns.phases < 1 or not impulses or min(impulses) <= 0:
        p.error("--seeds and --phases must be >= 1 and --impulses positive numbers (N·s)")
    grid = PushGrid(impulses_ns=impulses, phases=ns.phases, seeds=ns.seeds,
                    disturbances=ns.disturbances)
    env = TrainConfig(agent_type="gafrl-c", disturbances=ns.disturbances).env_config_dict()
    try:
        controllers = [controller_policy(spec, env) for spec in ns.controller]
    except ValueError as exc:
        p.error(str(exc))
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    cycle_s, com_height_m = gait_facts()
    bound = capture_point_bound(com_height_m)
    print(f"capture-point bound m·ω·d (m = {DEFAULT_GEOMETRY.total_mass_kg:.2f} kg, z = "
          f"{com_height_m:.3f} m, ω = {math.sqrt(GRAVITY_M_S2 / com_height_m):.2f} 1/s): "
          f"sagittal {bound['x']:.2f} N·s, frontal {bound['y']:.2f} N·s")
    print(hip_bound_text(com_height_m, bound))
    import pandas as pd

    walks, curves, summary = [], {}, []
    for interface, group in by_interface(controllers):
        with WorkerPool(interface, workers=ns.workers) as pool:
            for label, policy in group:
                rows = walk_grid(pool, policy, grid, cycle_s)
                walks += [{"controller": label, **r} for r in rows]
                curves[label] = j50_table(rows, impulses)
                summary += [{"controller": label, **r} for r in curves[label]]
                text = "  ".join(f"{r['direction']} {r['j50_ns']:.2f} [{r['j50_low_ns']:.2f}, "
                                 f"{r['j50_high_ns']:.2f}]" for r in curves[label])
                print(f"{label}: J50 (N·s, 95 % bootstrap) {text}", flush=True)
    pd.DataFrame(walks).to_csv(out / "push_recovery.csv", index=False)
    table = pd.DataFrame(summary)
    table.to_csv(out / "push_recovery_j50.csv", index=False)
    plot(curves, bound, impulses, out / "push_recovery.png")
    survival = table.set_index(["controller", "direction"])[
        [f"survival_{v:g}" for v in (0.0, *impulses)]]
    survival.columns = [f"{v:g}" for v in (0.0, *impulses)]
    print(f"\nsurvival share by impulse (N·s), {grid.seeds} seeds × {grid.phases} phases:")
    print(survival.to_string(float_format=lambda v: f"{v:.2f}"))
    print(f"wrote {out / 'push_recovery.csv'}, {out / 'push_recovery_j50.csv'}, "
          f"{out / 'push_recovery.png'}")
    return {"bound": bound, "j50": summary}


if __name__ == "__main__":
    main()
