"""Does the validation record still pick better champions at the top? An instrument for the
champion rule.

A robust run chooses its champion on M fixed validation seeds (16 by default), generation
after generation. Its learning curve walks the champion of each curve point on held-out seeds
the run never sees (``curve.csv``). This pairs the two: at every curve point after the start,
the champion's validation successes (``generations.csv`` at the point's generation) against
its held-out walks. It prints their correlation, over all points and over the points at or
above ``--top`` validation successes (where the champion rule chooses among good candidates),
with a 95 % bootstrap interval over runs; the held-out walks by validation successes; and
how the final champion compares with the one at ``--compare`` simulated seconds.

Runs whose curves are the same bytes (gafrl-a, gafrl-b and gafrl-c can train one champion)
count once.

    python experiments/champion_selection.py "results/paper/robust/*"
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path

import numpy as np
import pandas as pd

BOOTSTRAP_SEED = 20261224
"""SeedSequence entropy of the bootstrap over runs."""


def curve_points(run: Path) -> pd.DataFrame | None:
    """A run's curve points after the start, with its champion's validation record there:
    columns run, point_s, validation_successes, validation_seeds, held_out_successes,
    held_out_seeds (None for a folder without both CSVs)."""
    curve_csv, generations_csv = run / "curve.csv", run / "generations.csv"
    if not (curve_csv.is_file() and generations_csv.is_file()):
        return None
    curve = pd.read_csv(curve_csv)
    rows = pd.read_csv(generations_csv).set_index("generation")
    curve = curve[curve["generation"].isin(rows.index)]
    return pd.DataFrame({
        "run": run.name, "point_s": curve["point_s"].to_numpy(),
        "validation_successes": rows.loc[curve["generation"], "validation_successes"].to_numpy(),
        "validation_seeds": rows.loc[curve["generation"], "validation_seeds"].to_numpy(),
        "held_out_successes": curve["successes"].to_numpy(),
        "held_out_seeds": curve["seeds"].to_numpy()})


def distinct_runs(folders: list[Path]) -> list[Path]:
    """The folders with a curve, the first of each set whose curve.csv bytes are equal."""
    seen, kept = set(), []
    for folder in folders:
        path = folder / "curve.csv"
        if not path.is_file():
            continue
        data = path.read_bytes()
        if data not in seen:
            seen.add(data)
            kept.append(folder)
    return kept


def correlation(points: pd.DataFrame) -> float:
    """Pearson correlation of validation successes and held-out walks (nan if either is
    constant)."""
    x = points["validation_successes"].to_numpy(dtype=float)
    y = points["held_out_successes"].to_numpy(dtype=float)
    if len(x) < 2 or x.std() == 0 or y.std() == 0:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


def bootstrap_interval(points: pd.DataFrame, rng: np.random.Generator,
                       draws: int = 2000) -> tuple[float, float]:
    """95 % percentile interval of ``correlation`` with runs resampled with replacement."""
    groups = [g for _, g in points.groupby("run", sort=True)]
    values = []
    for _ in range(draws):
        pick = rng.integers(0, len(groups), len(groups))
        values.append(correlation(pd.concat([groups[i] for i in pick])))
    values = np.array(values)
    values = values[np.isfinite(values)]
    if not len(values):
        return float("nan"), float("nan")
    return float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))


def end_against(points: pd.DataFrame, compare_s: float) -> dict:
    """How many runs' final champion walks fewer, as many or more held-out seeds than the
    champion at ``compare_s``."""
    counts = {"fewer": 0, "as many": 0, "more": 0}
    for _, g in points.groupby("run", sort=True):
        at = g[g["point_s"] == compare_s]
        if at.empty or g["point_s"].max() <= compare_s:
            continue
        end = int(g.loc[g["point_s"].idxmax(), "held_out_successes"])
        then = int(at["held_out_successes"].iloc[0])
        counts["fewer" if end < then else "as many" if end == then else "more"] += 1
    return counts


def report(points: pd.DataFrame, top: int, compare_s: float, runs: int) -> str:
    """The printed report."""
    rng = np.random.default_rng(np.random.SeedSequence(BOOTSTRAP_SEED))
    upper = points[points["validation_successes"] >= top]
    lines = [f"{runs} distinct runs, {len(points)} curve points after the start "
             f"(validation on {int(points['validation_seeds'].max())} seeds, held-out on "
             f"{int(points['held_out_seeds'].max())})"]
    for label, part in (("all points", points), (f"validation >= {top}", upper)):
        low, high = bootstrap_interval(part, rng)
        lines.append(f"correlation, {label} ({len(part)}): {correlation(part):+.2f} "
                     f"[{low:+.2f}, {high:+.2f}]")
    lines.append("validation successes: points, mean held-out walks, range")
    for value, g in points.groupby("validation_successes", sort=True):
        walks = g["held_out_successes"]
        lines.append(f"  {int(value):>2}: {len(g):>3}  {walks.mean():5.1f}  "
                     f"{int(walks.min())}-{int(walks.max())}")
    counts = end_against(points, compare_s)
    lines.append(f"final champion against the one at {compare_s:,.0f} s: "
                 + ", ".join(f"{n} {k}" for k, n in counts.items()))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run folders or glob patterns")
    parser.add_argument("--top", type=int, default=13,
                        help="validation successes from which a point counts as the top")
    parser.add_argument("--compare", type=float, default=42000.0,
                        help="curve point (simulated s) the final champion is compared with")
    args = parser.parse_args(argv)
    folders = sorted({Path(p) for pattern in args.runs for p in glob.glob(pattern)})
    kept = distinct_runs(folders)
    frames = [f for f in (curve_points(run) for run in kept) if f is not None]
    if not frames:
        raise SystemExit(f"no run folder with curve.csv and generations.csv in {args.runs}")
    print(report(pd.concat(frames, ignore_index=True), args.top, args.compare, len(frames)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
