"""Table 5 over run seeds, with the statistics a claim needs (no plotting, no Ray).

Each finished run gives one record: its agent type, protocol and run seed, the iteration and
the simulated seconds of its first success (None if it never succeeded within its budget),
and its held-out successes. Per (type, protocol) the table gives the median and min–max of
both costs over the runs that succeeded, the count of runs that never did, and the held-out
successes pooled over the run seeds with a Wilson 95 % interval, and per seed, beside the
two references' (the untrained expert and the linear law) pooled on the same seeds.

The paper's ordering (Table 5: IV faster than III, III than II, II than I) is tested pair by
pair with a one-sided exact rank test (Mann–Whitney, by enumerating every split of the pooled
runs) on simulated seconds to success; a run that never succeeded ranks last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import combinations

from biped_marl.agents.paper import TABLE5_ITERATIONS

from biped_marl.workers.evaluation.quality import QUALITY_COLUMNS
from biped_marl.workers.evaluation.statistics import average_ranks, wilson_interval

PAPER_ORDER = ("gafrl-c", "gafrl-b", "gafrl-a", "garl")
"""Table 5's claimed order, fastest first: cases IV, III, II, I (33, 50, 59, 88 iterations)."""


@dataclass(frozen=True)
class RunRecord:
    """What Table 5 needs of one finished run."""

    agent: str
    protocol: str
    seed: int
    iterations_to_success: int | None
    sim_seconds_to_success: float | None
    held_out_successes: int
    held_out_seeds: int
    sim_seconds_total: float
    reference_successes: dict = field(default_factory=dict)
    """Held-out successes of each reference on the run's held-out seeds, by name."""
    stale: tuple = ()
    """The config fields in which the run differs from the current default plan (a run
    trained under an earlier default); empty when it is current."""
    quality: dict = field(default_factory=dict)
    """Balance quality (``workers.evaluation.quality.QUALITY_COLUMNS``) of the champion and of each
    reference on the run's held-out seeds, by controller name."""

    @classmethod
    def from_summary(cls, summary: dict, stale=()) -> "RunRecord":
        """The record of a run's summary.json (``stale``: the fields in which its config
        differs from the current plan's)."""
        return cls(agent=summary["agent"], protocol=summary["protocol"], seed=summary["seed"],
                   iterations_to_success=summary["iterations_to_success"],
                   sim_seconds_to_success=summary["sim_seconds_to_success"],
                   held_out_successes=summary["held_out_successes"],
                   held_out_seeds=summary["held_out_seeds"],
                   sim_seconds_total=summary["sim_seconds_total"],
                   reference_successes={row["controller"]: row["successes"]
                                        for row in summary.get("held_out", [])
                                        if row["controller"] != "champion"},
                   stale=tuple(stale),
                   quality={row["controller"]: {c: row.get(c, math.nan)
                                                for c in QUALITY_COLUMNS}
                            for row in summary.get("held_out", [])})


QUALITY_FIGURES = (("chatter", "chatter_{}_share", 1.0, 2), ("rms_cm", "zmp_rms_{}_m", 100.0, 1),
                   ("sm_hz", "smoothness_{}_hz", 1.0, 1))
"""Table 5's quality columns: (name, per-plane column, scale, digits)."""


def _quality(runs: list, controller: str) -> dict:
    """A controller's quality figures as "x / y", each the mean over the runs; "n/a" where a
    run did not measure it (run folders written before balance quality was measured)."""
    out = {}
    for name, column, scale, digits in QUALITY_FIGURES:
        planes = []
        for plane in ("x", "y"):
            values = [r.quality.get(controller, {}).get(column.format(plane), math.nan)
                      for r in runs]
            mean = math.fsum(values) / len(values) if values else math.nan
            planes.append("n/a" if math.isnan(mean) else f"{scale * mean:.{digits}f}")
        out[f"{controller}_{name}"] = " / ".join(planes)
    return out


def _median(values: list[float]) -> float | None:
    if not values:
        return None
    v = sorted(values)
    mid = len(v) // 2
    return float(v[mid]) if len(v) % 2 else (v[mid - 1] + v[mid]) / 2


def _span(values: list[float], digits: int = 0) -> str:
    if not values:
        return "none succeeded"
    low, high, med = min(values), max(values), _median(values)
    return f"{med:.{digits}f} [{low:.{digits}f}–{high:.{digits}f}]"


def table5_rows(records: list[RunRecord]) -> list[dict]:
    """One row per (type, protocol), in first-seen order."""
    groups: dict = {}
    for r in records:
        groups.setdefault((r.agent, r.protocol), []).append(r)
    references = list(dict.fromkeys(n for r in records for n in r.reference_successes))
    rows = []
    for (agent, protocol), runs in groups.items():
        runs = sorted(runs, key=lambda r: r.seed)
        done = [r for r in runs if r.iterations_to_success is not None]
        successes = sum(r.held_out_successes for r in runs)
        trials = sum(r.held_out_seeds for r in runs)
        low, high = wilson_interval(successes, trials)
        rows.append({
            "agent": agent, "protocol": protocol,
            "paper_case_iterations": TABLE5_ITERATIONS.get(agent),
            "run_seeds": ",".join(str(r.seed) for r in runs),
            "iterations_to_success": _span([r.iterations_to_success for r in done]),
            "sim_seconds_to_success": _span([r.sim_seconds_to_success for r in done]),
            "never_succeeded": len(runs) - len(done),
            "held_out": f"{successes}/{trials}",
            "held_out_wilson_95": f"[{low:.2f}, {high:.2f}]",
            "held_out_per_seed": " ".join(f"{r.held_out_successes}/{r.held_out_seeds}"
                                          for r in runs),
            **{f"{name}_held_out": _pooled_reference(runs, name) for name in references},
            "sim_seconds_total": round(sum(r.sim_seconds_total for r in runs)),
            "stale": _stale(runs),
            **_quality(runs, "champion"),
            **(_quality(runs, "linear") if "linear" in references else {}),
        })
    return rows


def _stale(runs: list[RunRecord]) -> str:
    """Which runs of a row were trained under an earlier default, and in what: "" when none;
    "seeds 0,1: champion, ranking" otherwise."""
    old = [r for r in runs if r.stale]
    if not old:
        return ""
    fields = sorted({f for r in old for f in r.stale})
    return f"seeds {','.join(str(r.seed) for r in old)}: {', '.join(fields)}"


def _pooled_reference(runs: list[RunRecord], name: str) -> str | None:
    """A reference's held-out successes pooled over ``runs`` ("k/n"); None unless every run
    walked it."""
    if not all(name in r.reference_successes for r in runs):
        return None
    return (f"{sum(r.reference_successes[name] for r in runs)}/"
            f"{sum(r.held_out_seeds for r in runs)}")


def rank_test(faster: list[float], slower: list[float]) -> float:
    """One-sided exact Mann–Whitney test that ``faster`` tends to smaller values than
    ``slower`` (math.inf for a run that never succeeded): the share of all splits of the
    pooled values whose ``faster`` rank sum is at most the observed one (midranks for ties).
    ValueError for an empty group."""
    if not faster or not slower:
        raise ValueError("rank_test needs at least one run in each group")
    pooled = list(faster) + list(slower)
    ranks = [float(rank) for rank in average_ranks(pooled)]
    observed = math.fsum(ranks[:len(faster)])
    total = at_most = 0
    for chosen in combinations(range(len(pooled)), len(faster)):
        total += 1
        at_most += math.fsum(ranks[i] for i in chosen) <= observed + 1e-9
    return at_most / total


def ordering_tests(records: list[RunRecord], protocol: str) -> list[dict]:
    """The paper's ordering, adjacent pair by adjacent pair, under one protocol."""
    cost = {}
    for r in records:
        if r.protocol == protocol:
            value = math.inf if r.sim_seconds_to_success is None else r.sim_seconds_to_success
            cost.setdefault(r.agent, []).append(value)
    out = []
    for faster, slower in zip(PAPER_ORDER, PAPER_ORDER[1:]):
        if faster not in cost or slower not in cost:
            continue
        out.append({"protocol": protocol, "claim": f"{faster} faster than {slower}",
                    "runs": f"{len(cost[faster])} vs {len(cost[slower])}",
                    "p_value": round(rank_test(cost[faster], cost[slower]), 4)})
    return out


def markdown(rows: list[dict]) -> str:
    """A Markdown table of ``rows`` (no optional dependency)."""
    if not rows:
        return ""
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join("" if r[k] is None else str(r[k]) for k in keys) + " |"
              for r in rows]
    return "\n".join(lines) + "\n"


def _references(row: dict) -> str:
    """" (expert k/n, linear k/n)" of a Table 5 row, or "" without references."""
    cells = [f"{key[:-len('_held_out')]} {value}" for key, value in row.items()
             if key.endswith("_held_out") and key != "held_out" and value is not None]
    return f" ({', '.join(cells)})" if cells else ""


SIGNIFICANCE = 0.05
"""The p-value below which the reading calls a pair of the paper's order supported."""


def reading(rows: list[dict], tests: list[dict]) -> str:
    """What the table shows, in Markdown bullets computed from it: the paper protocol's
    iterations beside the paper's, held-out walks beside the references, and which pairs
    of the paper's order the rank tests support (p < SIGNIFICANCE)."""
    lines = []
    for protocol in dict.fromkeys(r["protocol"] for r in rows):
        ours = [r for r in rows if r["protocol"] == protocol]
        paper = [r for r in ours if r["paper_case_iterations"] is not None]
        if paper:
            lines.append(f"- *{protocol}*: iterations to success, median [min–max] over run "
                         "seeds (the paper's Table 5 in brackets): " + "; ".join(
                             f"{r['agent']} {r['iterations_to_success']} "
                             f"({r['paper_case_iterations']:g})" for r in paper) + ".")
        lines.append(f"- *{protocol}*: held-out walks of 120 s, pooled, against the "
                     "references' on the same seeds: " + "; ".join(
                         f"{r['agent']} {r['held_out']}" + _references(r) for r in ours) + ".")
        mine = [t for t in tests if t["protocol"] == protocol]
        if mine:
            held = [t["claim"] for t in mine if t["p_value"] < SIGNIFICANCE]
            lines.append(f"- *{protocol}*: of the paper's {len(mine)} adjacent pairs, "
                         f"{len(held)} supported at p < {SIGNIFICANCE:g}"
                         + (f" ({', '.join(held)})" if held else "") + "; smallest p = "
                         f"{min(t['p_value'] for t in mine):g}.")
    return "\n".join(lines) + "\n"
