"""The reproduction's report: Table 5, the ordering tests, the cost of the runs, README.

``gafrl-reproduce`` (``workers/reporting/reproduce.py``) plans and runs; this module writes what the
finished runs show (``table5.csv``/``.md``, ``ordering.csv``, ``cost.csv``,
``cost_by_type.csv`` and the folder's README.md).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from biped_marl.workers.training.config import TrainConfig

if TYPE_CHECKING:
    import pandas as pd

ASSUMED_SIM_S_PER_WALL_S = 36.0
"""Throughput assumed for the first ETA, before any run has been measured (2 workers)."""


def run_cost(config: TrainConfig) -> dict:
    """Where a finished run's time went: simulated and wall seconds of its training and of
    its held-out walks (wall None where the run predates held_out_timing.json)."""
    import pandas as pd

    from biped_marl.workers.training.run_folder import HELD_OUT_TIMING

    run_dir = Path(config.out)
    summary = json.loads((run_dir / "summary.json").read_text())
    timing = run_dir / HELD_OUT_TIMING
    held_out_wall = (json.loads(timing.read_text())["held_out_wall_s"]
                     if timing.exists() else None)
    return {"agent": config.agent_type, "protocol": config.protocol, "seed": config.seed,
            "training_sim_s": summary["sim_seconds_total"],
            "training_wall_s": float(pd.read_csv(run_dir / "timings.csv")["total_s"].sum()),
            "held_out_sim_s": held_out_sim_seconds(run_dir),
            "held_out_wall_s": held_out_wall}


def write_costs(out: Path, costs: list[dict]) -> "pd.DataFrame":
    """cost.csv (one row per run) and cost_by_type.csv (sums per type and protocol): the
    measured wall time of the reproduction and where it went. Prints the second."""
    import pandas as pd

    frame = pd.DataFrame(costs)
    frame.to_csv(out / "cost.csv", index=False)
    by_type = frame.groupby(["protocol", "agent"], sort=False).agg(
        runs=("seed", "size"), training_sim_s=("training_sim_s", "sum"),
        training_wall_s=("training_wall_s", "sum"), held_out_sim_s=("held_out_sim_s", "sum"),
        held_out_wall_s=("held_out_wall_s", lambda w: w.sum(min_count=len(w)))).reset_index()
    by_type["sim_s_per_wall_s"] = by_type["training_sim_s"] / by_type["training_wall_s"]
    by_type = by_type.round(1)
    by_type.to_csv(out / "cost_by_type.csv", index=False)
    total = frame["training_wall_s"].sum() + frame["held_out_wall_s"].fillna(0).sum()
    print(by_type.to_string(index=False))
    print(f"measured wall time of the {len(frame)} runs: {total / 3600:.2f} h (held-out "
          f"walks of runs that predate held_out_timing.json not counted; runs that shared "
          f"the cores each count their own clock)")
    simulated = frame["training_sim_s"].sum() + frame["held_out_sim_s"].sum()
    print(f"simulated seconds of the {len(frame)} runs: {simulated:,.0f} (training and "
          f"held-out walks), {simulated / ASSUMED_SIM_S_PER_WALL_S / 3600:.2f} h at the plan's "
          f"{ASSUMED_SIM_S_PER_WALL_S:g} simulated s per wall s")
    return by_type


def held_out_sim_seconds(run_dir: Path) -> float:
    """Simulated seconds of a finished run's held-out walks (0 before they ran)."""
    import pandas as pd

    path = run_dir / "held_out.csv"
    if not path.exists():
        return 0.0
    frame = pd.read_csv(path)
    return float(frame["steps"].sum() / frame["control_hz"].iloc[0])


def write_tables(out: Path, records: list, by_type=None) -> tuple[list, list]:
    """table5.csv/.md, ordering.csv and README.md from the runs' records (and, in the
    README, the cost per type of :func:`write_costs` when given)."""
    import pandas as pd

    from biped_marl.workers.reporting.table5 import markdown, ordering_tests, reading, table5_rows

    rows = table5_rows(records)
    tests = [t for protocol in ("paper", "robust") for t in ordering_tests(records, protocol)]
    pd.DataFrame(rows).to_csv(out / "table5.csv", index=False)
    (out / "table5.md").write_text(markdown(rows))
    pd.DataFrame(tests, columns=["protocol", "claim", "runs", "p_value"]).to_csv(
        out / "ordering.csv", index=False)
    print(pd.DataFrame(rows).to_string(index=False))
    for t in tests:
        print(f"{t['protocol']}: {t['claim']}? one-sided exact rank test on simulated seconds "
              f"to success ({t['runs']} runs): p = {t['p_value']}")
    (out / "README.md").write_text(
        "# Table 5 over run seeds\n\nWritten by `gafrl-reproduce` from the finished runs; why "
        "it reads as it does is in docs/experiments/reproduction.md.\n\n" + markdown(rows)
        + "\n## What it shows\n\n" + reading(rows, tests)
        + "\n## The paper's ordering, pair by pair\n\nOne-sided exact Mann–Whitney test on "
        "simulated seconds to success; a run that never succeeded ranks last. No claim beyond "
        "the p-values.\n\n" + markdown(tests)
        + ("" if by_type is None else "\n## Where the time went\n\nPer type and protocol, "
           "summed over run seeds (wall seconds measured on this machine's 2 cores; "
           "`cost.csv` has each run).\n\n" + markdown(
               by_type.astype(object).where(by_type.notna(), None).to_dict("records"))))
    return rows, tests
