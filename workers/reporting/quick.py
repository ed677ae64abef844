"""The main job of a fresh clone (``gafrl-reproduce --quick``): a short run that shows learning.

One robust gafrl-c run with the default protocol (run seed 0) and a small budget of
``QUICK_BUDGET_S`` simulated seconds; its champion then walks ``QUICK_HELD_OUT`` held-out
seeds of 120 s beside the untrained expert (where the search started) and the linear law
(3, 1). It prints the three side by side with Wilson 95 % intervals, says plainly whether the
champion is clearly ahead of the expert (intervals apart) and where it stands against the
law, and writes the learning curve (the champion's held-out walk rate at the start, after
8,000 s and at the end) and the champion's ZMP tracking as PNGs. About 22,000 simulated
seconds in all: under 10 minutes on 2 cores.
"""

from __future__ import annotations

import json
from pathlib import Path

from biped_marl.workers.training.config import TrainConfig

QUICK_BUDGET_S = 16000.0
"""Training budget of the quick job (simulated s): about six generations of the default."""
QUICK_HELD_OUT = 20
"""Held-out seeds of the quick job (120 s each)."""
QUICK_CURVE_POINTS_S = (0.0, 8000.0)
"""The quick job's learning-curve points before its end (s): the start, which is the
untrained expert (read off its reference walks), and the champion after the generation
that passes 8,000 s."""
TRACKING_RESOLUTION_M = 0.0005
"""The RMS ZMP error difference (m) below which the quick job calls the champion's tracking
the law's: half the printed 0.1 cm."""
QUICK = {"agent_type": "gafrl-c", "seed": 0, "max_sim_seconds": QUICK_BUDGET_S,
         "held_out_seeds": QUICK_HELD_OUT}
"""The quick job's TrainConfig fields; everything else is the default."""


def verdict(rows: dict, start: str = "table3") -> list[str]:
    """Plain sentences on the champion against the expert and the linear law, from their
    held-out summaries (by controller name); ``start`` is where the search started
    (``TrainConfig.start``)."""
    champion, expert, law = rows["champion"], rows["expert"], rows["linear"]
    if start == "table3":
        lines = [_against_expert(champion, expert)]
    else:
        lines = [f"The search started at the hand-tuned linear law (3, 1) as a fuzzy surface "
                 f"(--start {start}), not at the untrained expert, which walks "
                 f"{expert['successes']} of these seeds."]
    if champion["wilson_high"] < law["wilson_low"]:
        lines.append(f"It is still clearly behind the hand-tuned linear law (3, 1); full runs "
                     f"({TrainConfig.max_sim_seconds:,.0f} simulated s) reach the law's rate: "
                     f"see the README.")
    elif champion["successes"] < law["successes"]:
        lines.append(f"It walks fewer seeds than the hand-tuned linear law (3, 1) "
                     f"({champion['successes']} against {law['successes']}), within the "
                     f"intervals.")
    else:
        lines.append("It walks as many seeds as the hand-tuned linear law (3, 1) or more.")
    lines.append(_tracking(champion, law))
    return lines


def _tracking(champion: dict, law: dict) -> str:
    """The sentence on the champion's RMS ZMP error against the law's, per plane, read at
    the printed resolution (``TRACKING_RESOLUTION_M``)."""
    gaps = {name: law[f"zmp_rms_{plane}_m"] - champion[f"zmp_rms_{plane}_m"]
            for plane, name in (("x", "sagittal"), ("y", "frontal"))}
    closer = [name for name, gap in gaps.items() if gap >= TRACKING_RESOLUTION_M]
    looser = [name for name, gap in gaps.items() if gap <= -TRACKING_RESOLUTION_M]
    if not closer and not looser:
        return "It tracks the desired ZMP as closely as the law (within 0.05 cm per plane)."
    parts = [f"more closely than the law in the {' and '.join(closer)} plane"] if closer else []
    parts += [f"less closely in the {' and '.join(looser)} plane"] if looser else []
    return f"It tracks the desired ZMP {', and '.join(parts)}."


def _against_expert(champion: dict, expert: dict) -> str:
    """The sentence on a champion whose search started at the untrained expert."""
    if champion["wilson_low"] > expert["wilson_high"]:
        return ("The champion walks clearly more held-out seeds than the untrained expert "
                "it started from (the Wilson intervals are apart).")
    if champion["successes"] > expert["successes"]:
        return ("The champion walks more held-out seeds than the expert, but the intervals "
                "overlap: this short run does not show learning beyond doubt.")
    return ("The champion walks no more held-out seeds than the expert: this short run did "
            "not learn.")


def run_quick(out: Path, workers: int) -> dict:
    """Train (or resume, or read) the quick job; print and draw its champion against the
    references."""
    from biped_marl.workers.reporting.figures import plot_learning_curve, plot_zmp_tracking
    from biped_marl.workers.pool.ray_pool import WorkerPool
    from biped_marl.workers.training.run_folder import RunFolder
    from biped_marl.workers.training.trainer import Trainer

    config = TrainConfig(**QUICK, workers=workers, out=str(out))
    folder = RunFolder(out)
    if (out / "summary.json").exists():
        print(f"{out} holds a finished quick run; showing it (delete the folder to train again)")
        summary = json.loads((out / "summary.json").read_text())
    else:
        resume = (out / "checkpoint.json").exists()
        saved = folder.open(config.result_affecting(), resume=resume, overwrite=not resume)
        print(f"{'resuming' if resume else 'training'} robust gafrl-c (population "
              f"{config.options.population}, from --start {config.start}, budget "
              f"{config.max_sim_seconds:.0f} simulated s) -> {out}", flush=True)
        with WorkerPool(config.env_config_dict(), workers=workers) as pool:
            summary = Trainer(config, pool, curve_points_s=QUICK_CURVE_POINTS_S).run(
                folder=folder, saved=saved)
    rows = {row["controller"]: row for row in summary["held_out"]}
    print(f"\nheld-out seeds walked 120 s, of {QUICK_HELD_OUT} (Wilson 95 %), and balance "
          "quality (chatter share x / y, RMS ZMP error x / y):")
    for name, label in (("expert", "untrained expert"), ("champion", "trained champion"),
                        ("linear", "linear law (3, 1)")):
        r = rows[name]
        print(f"  {label:>18}: {r['successes']:2d}/{r['seeds']} [{r['wilson_low']:.2f}, "
              f"{r['wilson_high']:.2f}]  chatter {r['chatter_x_share']:.2f} / "
              f"{r['chatter_y_share']:.2f}  RMS {100 * r['zmp_rms_x_m']:.1f} / "
              f"{100 * r['zmp_rms_y_m']:.1f} cm")
    for line in verdict(rows, config.start):
        print(line)
    curve = plot_learning_curve(out, out / "learning_curve.png")
    tracking = plot_zmp_tracking(out / "zmp_last.csv", out / "zmp_tracking.png",
                                 "Sagittal ZMP tracking of the quick job's champion")
    print(f"wrote {curve} and {tracking}")
    return summary
