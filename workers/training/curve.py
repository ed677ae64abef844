"""The learning curve of a run: its champion at fixed simulated times, walked on held-out seeds.

A curve point at ``t`` simulated seconds is the champion that the same run would have
returned with a budget of ``t``: a run stops before a generation once it has spent its
budget, so that is the champion after the first generation whose total reaches ``t`` (at
``t = 0``, the start pair). The trainer snapshots each point's genomes as it passes it
(:func:`snapshot_due`); the snapshots live in the checkpoint, so a resumed run keeps them.
After the held-out evaluation every snapshot walks the first ``CURVE_SEEDS`` of the run's
held-out seeds (a prefix of them, so the final point is read off the held-out walks
themselves) and ``curve.csv`` gets walks, chatter and RMS ZMP error per plane at each point.

The walks never touch a training stream: the run's other outputs are the same bytes with
or without them.
"""

from __future__ import annotations

import numpy as np

from biped_marl.workers.evaluation import quality

CURVE_POINTS_S = (0.0, 7000.0, 14000.0, 28000.0, 42000.0)
"""Simulated times (s) of the curve's points before the run's end, which is always one."""
CURVE_SEEDS = 20
"""Held-out seeds (the first of the run's) that each curve point walks, 120 s each."""
CURVE_FILE = "curve.csv"
"""The run folder's learning curve."""
CURVE_COLUMNS = ["point_s", "generation", "sim_seconds", "successes", "seeds",
                 "chatter_x_share", "chatter_y_share", "zmp_rms_x_m", "zmp_rms_y_m"]
"""Columns of curve.csv: the point (s; the run's budget for the last), the generation and
simulated seconds (s) at which its champion was taken, its walks of 120 s out of ``seeds``,
and the pooled chatter share and RMS ZMP error (m) per plane (``workers.evaluation.quality.pooled``)."""


def snapshot_due(snapshots: list, sim_seconds: float, generation: int,
                 genomes: dict, budget_s: float,
                 points_s: tuple[float, ...] = CURVE_POINTS_S) -> list:
    """The snapshots with the points of ``points_s`` (below the budget) that
    ``sim_seconds`` has reached and no snapshot has yet: each records ``generation``,
    ``sim_seconds`` and the genomes per agent (plain lists)."""
    taken = {s["point_s"] for s in snapshots}
    new = [{"point_s": p, "generation": generation, "sim_seconds": sim_seconds,
            "genomes": {a: np.asarray(g, dtype=float).tolist() for a, g in genomes.items()}}
           for p in points_s if p < budget_s and p not in taken and sim_seconds >= p]
    return list(snapshots) + new


def curve_seed_count(held_out_seeds: int) -> int:
    """How many held-out seeds the curve walks for a run with ``held_out_seeds``."""
    return min(CURVE_SEEDS, held_out_seeds)


def curve_row(point_s: float, generation: int, sim_seconds: float, rows: list[dict]) -> dict:
    """One line of curve.csv from a champion's walks (held-out rows)."""
    figures = quality.pooled(rows)
    return {"point_s": point_s, "generation": generation, "sim_seconds": sim_seconds,
            "successes": sum(bool(r["success"]) for r in rows), "seeds": len(rows),
            **{c: figures[c] for c in CURVE_COLUMNS[5:]}}


def genome_key(actor_kind: str, genomes: dict) -> str:
    """A key equal for two policies that decode to the same actors."""
    return repr((actor_kind, sorted((a, np.asarray(g, dtype=float).tolist())
                                    for a, g in genomes.items())))


def curve_rows(snapshots: list, actor_kind: str, walk, known: dict, final: dict,
               count: int) -> list[dict]:
    """curve.csv's rows: each snapshot's walks of the first ``count`` held-out seeds, then
    the final point (``final``: point_s, generation, sim_seconds, rows). A snapshot whose
    genomes ``known`` holds (``genome_key`` -> held-out rows: the final champion, the
    expert) is read off those rows; any other is walked once by ``walk(genomes) -> rows``."""
    walked = {key: rows[:count] for key, rows in known.items()}
    out = []
    for snap in snapshots:
        key = genome_key(actor_kind, snap["genomes"])
        if key not in walked:
            walked[key] = walk(snap["genomes"])
        out.append(curve_row(snap["point_s"], snap["generation"], snap["sim_seconds"],
                             walked[key]))
    out.append(curve_row(final["point_s"], final["generation"], final["sim_seconds"],
                         final["rows"][:count]))
    return out
