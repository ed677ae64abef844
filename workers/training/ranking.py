"""How the robust protocol ranks genomes: survival first, then balance-quality grades.

``ranking_key`` builds a genome's key from its K windows; ``ranks`` turns keys into the
fitness values the GA is told (only their order matters: binary tournaments and CMA-ES
weights by rank).
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from biped_marl import fixed_order

from biped_marl.workers.evaluation.quality import (MARGIN_CAP_M, MARGIN_GRADE_LEVELS_M, PLANES,
                      SMOOTH_GRADE_SHARES, TRACKING_GRADE_RMS_M)

MARGIN_CAPPED_LEVELS_M = tuple(level for level in MARGIN_GRADE_LEVELS_M if level <= MARGIN_CAP_M)
"""The margin levels of ranking "graded-margin-capped" (m): −1.0 to 3.0 cm."""


def survival_key(windows: list) -> tuple[int, float]:
    """(windows survived, time survived in s): the first two keys of the robust ranking."""
    survived = sum(not w.fell for w in windows)
    walked = fixed_order.fsum([w.walk_time_s for w in windows])
    return survived, walked


@dataclass(frozen=True)
class GenomeWindows:
    """What a ranking sees of one genome in one generation: its K windows and the critic's
    view of them."""

    windows: list
    """The genome's K rollout results (``evaluation.RolloutResult``)."""
    agent: str
    """The agent whose genome is ranked ("agent_x" or "agent_y")."""
    critic_on: bool
    """Whether the critic's keys count (from generation ``critic_warmup_generations``)."""
    critic_score: float
    """The critic's 1/(mean|r̂| + ε) over the windows."""

    @property
    def survived(self) -> int:
        """Windows survived."""
        return survival_key(self.windows)[0]

    @property
    def walked(self) -> float:
        """Time survived over the windows (s)."""
        return survival_key(self.windows)[1]

    @property
    def value(self) -> float:
        """The critic's mean value v(x) over the states walked; 0 before the warm-up ends."""
        if not self.critic_on:
            return 0.0
        return fixed_order.mean([r.agents[self.agent].mean_value for r in self.windows])

    @property
    def smoothness(self) -> int:
        """``smoothness_grade`` in the agent's plane."""
        return smoothness_grade(self.windows, self.agent)

    @property
    def tracking(self) -> int:
        """``tracking_grade`` in the agent's plane."""
        return tracking_grade(self.windows, self.agent)

    @property
    def margin_capped(self) -> int:
        """``margin_grade`` at MARGIN_CAPPED_LEVELS_M (up to MARGIN_CAP_M)."""
        return margin_grade(self.windows)



RANKINGS: dict[str, tuple[str, ...]] = {
    "graded-tracking": ("survived", "smoothness", "tracking", "walked", "value"),
    "graded-margin-capped": ("survived", "margin_capped", "smoothness", "tracking", "walked",
                             "value"),
}
"""The robust protocol's rankings: name -> the ``GenomeWindows`` properties that make a
genome's key, compared in this order (higher is better). The first is the robust default; a
new ranking is one entry here (``ranking_key`` documents them)."""
KEY_FIELDS = tuple(dict.fromkeys(f for fields in RANKINGS.values() for f in fields))
"""Every key field of some ranking, once, in the order the registry first names them."""


def ranking_key(options, generation: int, agent: str, windows: list,
                critic_score: float) -> tuple:
    """The robust ranking key of one genome from its K windows (higher is better), for the
    ranking ``options.ranking`` (``RobustOptions``).

    - ``graded-tracking`` (recipe ``robust``): windows survived, then the graded smoothness
      of the survived windows in the agent's plane (``smoothness_grade``: the chatter share
      against the levels SMOOTH_GRADE_SHARES), then their graded tracking
      (``tracking_grade``: the RMS ZMP error in the agent's plane in steps of 0.5 cm), then
      time survived, then the critic's mean value v(x) over the states walked: its estimate
      of the discounted reinforcement those states earn;
    - ``graded-margin-capped`` (recipe ``law-start``): as ``graded-tracking``, with the
      survived windows' outer capture-point margin (``margin_grade``: each window's
      smallest frontal margin inside the feet's outer edges, graded up to MARGIN_CAP_M)
      right after the windows survived.

    Before ``critic_warmup_generations`` the critic's value is 0 (ties).
    """
    try:
        fields = RANKINGS[options.ranking]
    except KeyError:
        raise ValueError(f"ranking must be one of {list(RANKINGS)}, got "
                         f"{options.ranking!r}") from None
    genome = GenomeWindows(windows, agent, generation >= options.critic_warmup_generations,
                           critic_score)
    return tuple(getattr(genome, f) for f in fields)


def deciding_shares(keys: list[tuple], fields: tuple[str, ...]) -> dict[str, float]:
    """Which key field decides the order of two genomes, over every pair of a population's
    ``keys``: field (or "tie") -> the share of pairs whose keys first differ there. A binary
    tournament between two distinct random genomes is decided by field f with probability
    ``shares[f]``. One genome: no pairs, every share 0."""
    counts = dict.fromkeys((*fields, "tie"), 0)
    for i, first in enumerate(keys):
        for second in keys[i + 1:]:
            where = next((f for f, a, b in zip(fields, first, second) if a != b), "tie")
            counts[where] += 1
    pairs = len(keys) * (len(keys) - 1) // 2
    return {f: (n / pairs if pairs else 0.0) for f, n in counts.items()}


def _plane(agent: str) -> str:
    """The plane an agent balances in ("x" for agent_x, "y" for agent_y)."""
    return PLANES[0] if agent == "agent_x" else PLANES[1]


def smoothness_grade(windows: list, agent: str) -> int:
    """Sum over the survived windows of the chatter levels (SMOOTH_GRADE_SHARES) that the
    share of steps chattering in the agent's plane stays at or under: 0 to 8 per window, 8
    for a window that chatters on at most SMOOTH_CHATTER_SHARE of its steps."""
    return _levels_met(windows, f"chatter_{_plane(agent)}_share", SMOOTH_GRADE_SHARES)


def tracking_grade(windows: list, agent: str) -> int:
    """Sum over the survived windows of the RMS error levels (TRACKING_GRADE_RMS_M, m) that
    the window's RMS ZMP tracking error in the agent's plane stays at or under: 0 to 15 per
    window."""
    return _levels_met(windows, f"zmp_rms_{_plane(agent)}_m", TRACKING_GRADE_RMS_M)


def margin_grade(windows: list, levels: tuple = MARGIN_CAPPED_LEVELS_M) -> int:
    """Sum over the survived windows of the margin ``levels`` (m) that the window's smallest
    outer capture-point margin reaches: 0 to len(levels) per window."""
    return sum(sum(w.quality["outer_margin_y_min_m"] >= level for level in levels)
               for w in windows if not w.fell)


def _levels_met(windows: list, figure: str, levels: tuple) -> int:
    """Sum over the survived windows of the ``levels`` that their quality ``figure`` stays at
    or under (the grades: lower figures are better)."""
    return sum(sum(w.quality[figure] <= level for level in levels)
               for w in windows if not w.fell)


def ranks(keys: list[tuple]) -> np.ndarray:
    """Fitness values that order genomes as ``keys`` do (equal keys, equal fitness)."""
    distinct = sorted(set(keys))
    position = {k: i for i, k in enumerate(distinct)}
    return np.array([float(position[k]) for k in keys])
