"""Training configuration, validated before Ray starts, and the env config that workers build."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from biped_marl.agents.agent_types import STARTS, SURFACES, actor_kind, get_agent_type
from biped_marl.agents.ga import GAConfig
from biped_marl.agents.paper import CROSSOVER_PROBABILITY, SUCCESS_WALK_TIME_S

from biped_marl.workers.pool.envs import env_config_from_dict
from biped_marl.workers.training.defaults import BASE_DEFAULTS, PROTOCOL_DEFAULTS, type_defaults
from biped_marl.workers.training.ranking import RANKINGS

NON_RESULT_FIELDS = frozenset({"workers", "address", "out", "max_generations",
                               "max_sim_seconds", "reference_cache", "trace_digits"})
"""TrainConfig fields that say where and how long a run executes, not what it computes."""
OPTION_NAMES = {"agent_type": "--agent"}
"""Fields whose command-line option is not ``--field-name``."""
OPTION_ALIASES = {"start": ("--fuzzy-start",)}
"""Older options of renamed fields (``RENAMED_FIELDS``), still parsed, so that the commands
recorded in run folders before a rename run as written."""
FLAG_NAMES = {"stop_on_success": "--keep-going", "common_seeds": "--no-common-seeds",
              "critics_learn_from_champion": "--no-critics-learn-from-champion"}
"""Boolean fields whose command-line option switches them off (the field defaults to True, or
to the protocol's; ``stop_on_success`` also has ``STOP_FLAG`` to switch it on)."""
STOP_FLAG = "--stop-on-success"
"""The option that sets ``stop_on_success`` (the robust protocol keeps going by default)."""
PAPER_FIXED = ("champion", 1, "survival", "validated")
"""partner, validation_top_k, ranking and champion as paper-protocol configs record them (the
options do not apply to paper)."""
CHOICES = {"pairing": ("coevolution", "index"),
           "ranking": tuple(RANKINGS),
           "champion": ("smooth", "sturdy", "calm", "sufficient", "validated", "argmax"),
           "partner": ("best", "champion"), "fuzzy_surface": tuple(SURFACES), "start": tuple(STARTS),
           "champion_floor": ("none", "start")}
"""Allowed values of the robust protocol's switches (the ablation's alternatives second)."""


def option_name(field_name: str) -> str:
    """The ``gafrl-train`` option of a TrainConfig field."""
    return OPTION_NAMES.get(field_name, "--" + field_name.replace("_", "-"))


@dataclass(frozen=True)
class TrainConfig:
    """One training run (the ``gafrl-train`` CLI parses into this)."""

    agent_type: str = "gafrl-c"
    """Agent type (option ``--agent``): garl, gafrl-a, gafrl-b, gafrl-c, frl-nn, frl-a, frl-b, frl-c,
    cmaes-fuzzy (the CMA-ES baseline: its σ0 is --init-noise, its λ --population; the GA's
    crossover and mutation options do not apply) or ga-linear (the linear-law baseline: the
    GA searches the two gains (k1, k2) per agent, from the expert's local gains)."""
    seed: int = 0
    """Run seed: every random stream of the run derives from it."""
    workers: int | None = None
    """Ray actors, each holding one env; None: 2 on a local Ray, the cluster's CPUs when
    joining one."""
    address: str | None = None
    """Existing Ray cluster to join (host:port or "auto"); None starts a local Ray."""
    protocol: str | None = None
    """Fitness protocol, "robust" or "paper" (``workers.training.protocols``); None: robust for GA
    types, paper for FRL types (which learn online and accept only paper)."""
    population: int | None = None
    """GA population per agent; None: the protocol's (paper 100, robust 20)."""
    window_s: float | None = None
    """GA evaluation window W (s); None: the protocol's. paper: 6 s, five gait cycles of
    1.2 s, which outlasts the time in which a poor law falls (about 5 s with no correction);
    with two cycles the GA bred champions that fell just after the window. robust: 8 s."""
    max_generations: int = 100
    """Stop after this many iterations if no success came first."""
    out: str = "results/run"
    """Output directory."""
    crossover_probability: float = CROSSOVER_PROBABILITY
    """GA crossover probability (paper: 0.9)."""
    mutation_probability: float | None = None
    """Probability that a child is mutated at one site; None: the protocol's (paper 0.1)."""
    mutation_range: float | None = None
    """A mutation adds U(−range, range) gene scales; None: the protocol's (paper 1)."""
    init_noise: float | None = None
    """Spread of the start population around the expert, in gene scales (fuzzy actors);
    None: the protocol's (paper 0.1)."""
    window_push_interval_s: float | None = None
    """Pushes in the GA's windows come every U(I/2, I) s, the first one too (the task's own
    sizes and directions); 0 keeps the task's timing; None: the protocol's (paper 0, robust
    2 s). The validation, champion and held-out walks always meet the task itself. Why:
    the task pushes every 4-8 s, so 8 s windows met one or two pushes and nearly every
    genome survived them all (docs/experiments/learning.md)."""
    window_push_scale: float | None = None
    """The push impulses of the GA's windows are this many times the task's (sizes drawn
    from the task's range, then scaled); None: the protocol's (paper 1, robust 1). Above 1
    the windows stay hard when most genomes survive the task's own pushes."""
    scenarios: int = 6
    """robust: K scenario seeds per generation, the same for every evaluation."""
    validation_seeds: int = 16
    """robust: M validation seeds, fixed for the run; success means 120 s on all M."""
    validation_top_k: int | None = None
    """robust: the top k genomes of each agent are validated (with the other's partner);
    0: only the generation's best pair is, against the incumbent; None: the protocol's
    (robust 0; paper validates nothing)."""
    pairing: str = "coevolution"
    """robust: "coevolution" (each genome walks with the other agent's champion) or
    "index" (pair i of the two populations walks together, as in paper)."""
    common_seeds: bool = True
    """robust: every evaluation of a generation sees the same K seeds (else its own)."""
    ranking: str | None = None
    """robust: "smooth" (windows survived, then windows survived with the agent's plane
    chattering on at most 25 % of the steps, then time survived, then the critic's mean
    value v(x) of the states walked: its estimate of the reinforcement they earn),
    "smooth-first" (the same keys, windows survived smoothly first), "graded" (windows
    survived, then the survived windows' chatter in the agent's plane graded in steps of
    0.1, then time survived, then the critic's mean value), "graded-tracking" (as
    "graded", with the survived windows' RMS ZMP error in the agent's plane graded in steps
    of 0.5 cm after the chatter grade), "graded-pushes" (as "graded-tracking", with, right
    after the windows survived, the genome's push grade: single pushes near the
    capture-point bound survived in its plane's weaker direction, four more walks per genome
    and generation; ``workers.training.push_grade``), "graded-margin" (as "graded-tracking", with,
    right after the windows survived, the survived windows' smallest frontal capture-point
    margin inside the feet's outer edges graded in steps of 0.5 cm; ``ranking.margin_grade``),
    "graded-margin-capped" (as "graded-margin", the margin graded only up to 3 cm, so it
    ranks only the windows that come near the outer edges; ``quality.MARGIN_CAP_M``),
    "value" (windows
    survived, time survived, then the critic's mean value), "survival" (the same, then
    the critic's 1/(mean|r̂| + ε)), "tracking" (the same, then the measured Table 4
    reinforcement: no critic) or "critic" (the paper's per-window 1/|r̂| with the faller
    cap, averaged over the K windows); ``ranking.ranking_key``. None: the protocol's
    (robust "graded-tracking"; paper has no ranking and keeps "survival")."""
    champion: str | None = None
    """robust: "smooth" (the best of the candidates on the M validation seeds: most seeds
    walked, then the smallest RMS ZMP tracking error of its walks, then the longest walk;
    success also needs their chatter at most 0.25 in each plane), "sturdy" (as "smooth",
    among the candidates that also take pushes near the capture-point bound about as well
    as the best: ``workers.training.push_validation``), "calm" (as "smooth", with
    a seed counted only when its walk is also smooth: chatter at most 0.25 in each plane),
    "sufficient" (as "smooth", with each plane's RMS error counted only down to 95 % of the
    start pair's, so a champion that tracks that well is replaced only by one that walks
    more validation seeds or longer; needs ``champion_floor`` "start"), "validated" (most seeds
    walked, then the longest walk; success is all M seeds) or "argmax" (the top genome of
    each agent, validated only for the success test); None: the protocol's (robust
    "smooth"; paper keeps "validated")."""
    champion_floor: str | None = None
    """robust, champion rules "smooth", "sturdy", "calm" and "sufficient": "none" (a candidate
    may trail the best record by the rule's slack of one validation seed) or "start" (it must
    also walk at least as many validation seeds as the start pair, the run's first incumbent:
    the search never trades a walked seed of its start for tracking;
    ``validation.select_champion``). None: "none"."""
    confirmation_seeds: int = 0
    """robust, ``champion_floor`` "start": the C seeds after the M validation seeds (the same
    stream) that a candidate chosen over the incumbent, and the start pair once, also walk;
    it takes over only if it walks at least as many of the M + C seeds as the start (0: no
    confirmation; ``workers.training.confirmation``)."""
    champion_shrink: float | None = None
    """robust, population-searched fuzzy and linear actors: the share f of the champion's
    departure from its search's start that the run returns: each agent's decoded actor is
    (1 − f)·start + f·champion (1: the champion itself; ``agent_types.shrunk_toward_start``).
    The search never sees it: it shapes the policy written and walked on the held-out seeds.
    None: 1."""
    partner: str | None = None
    """robust, coevolution: whom each genome walks with: "champion" (the other agent's
    validated champion) or "best" (the other agent's top genome of the previous generation,
    as under argmax; the champion is still the validated best); None: the protocol's
    (robust "best"; paper has no partner)."""
    critic_warmup_generations: int = 0
    """robust: generations in which the critic's score does not enter the ranking."""
    fuzzy_surface: str | None = None
    """robust, fuzzy actors: "free" (the paper's ASN: each group of MF centres evolves
    freely) or "odd" (the centres mirrored about zero: θ(−Δzmp, −Δżmp) = −θ(Δzmp, Δżmp)
    and no command at zero error, as for a linear law; ``agents.asn``). None: "free"."""
    start: str | None = None
    """robust, fuzzy and linear actors: where the search starts: "table3" (the paper's §5.1:
    Table 3's MFs, or their local gains for a linear law), "law" (the reference linear law
    (3, 1): Table 3's rules with the input MFs stretched so that the surface is that law on
    its inner cells, or the two gains) or "law-wide" (that law out to the ±10° swing limit
    along each input, where "law"'s surface stops at 6.6°; ``agent_types.STARTS``). None:
    "table3", where the paper starts (``defaults.LAW_START_OPTIONS`` is the "started at
    the answer" baseline)."""
    max_sim_seconds: float = 56000.0
    """Training budget (simulated s: windows, validation and champion walks, not the final
    held-out walks); a run stops before a generation once it has spent it, so the last
    generation may overshoot it (by up to about 4,200 s under robust): 56,000 keeps a run
    within 60,000."""
    reference_cache: str | None = None
    """Folder caching the references' held-out walks; None: the run folder."""
    trace_digits: int = 6
    """Significant digits of the ZMP traces written (17 keeps every bit)."""
    feedback: str | None = None
    """Evaluative feedback; None takes the agent type's. A contradiction is an error."""
    disturbances: str = "default"
    """Disturbance preset of the env: default, hard or none."""
    control_hz: int = 60
    """Env control rate (Hz)."""
    max_walk_time_s: float = SUCCESS_WALK_TIME_S
    """Length of a champion trial and the success criterion (s; §5.3: 120)."""
    critics_learn_from_champion: bool = True
    """Whether the critics also learn from each champion trial."""
    success_trials: int = 1
    """Champion trials per iteration, each from its own seed; the iteration succeeds only if
    every one does. The paper's protocol is 1 (GA types only; an FRL iteration is one trial)."""
    stop_on_success: bool | None = None
    """Stop at the first successful iteration; --stop-on-success sets it. None: the
    protocol's (paper stops, as the paper's protocol does; robust trains for the whole
    budget, because its champion keeps improving in tracking after the first success)."""
    held_out_seeds: int = 50
    """Held-out seeds (120 s walks) on which the final champion and the references are
    evaluated."""
    frl_learning_rate: float = 0.01
    """η of the FRL actor update."""

    def __post_init__(self) -> None:
        agent_type = get_agent_type(self.agent_type)  # raises on an unknown type
        if self.protocol is None:
            object.__setattr__(self, "protocol",
                               "paper" if agent_type.learning == "frl" else "robust")
        if self.protocol not in PROTOCOL_DEFAULTS:
            raise ValueError(f"protocol must be one of {sorted(PROTOCOL_DEFAULTS)}, got "
                             f"{self.protocol!r}")
        if agent_type.learning == "frl" and self.protocol != "paper":
            raise ValueError(f"agent type {self.agent_type!r} learns online and accepts only "
                             f"--protocol paper, got {self.protocol!r}")
        if agent_type.search == "cmaes" and self.protocol != "robust":
            raise ValueError(f"agent type {self.agent_type!r} is the robust protocol's CMA-ES "
                             f"baseline and accepts only --protocol robust, got "
                             f"{self.protocol!r}")
        floor_given = self.champion_floor is not None
        for name, value in [*type_defaults(self.protocol, agent_type).items(),
                            *PROTOCOL_DEFAULTS[self.protocol].items()]:
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        for name, allowed in CHOICES.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {list(allowed)}, got "
                                 f"{getattr(self, name)!r}")
        for name in ("scenarios", "validation_seeds", "held_out_seeds"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("validation_top_k", "critic_warmup_generations"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
        if not (isinstance(self.max_sim_seconds, (int, float))
                and self.max_sim_seconds > 0 and not math.isnan(self.max_sim_seconds)):
            raise ValueError(f"max_sim_seconds must be > 0, got {self.max_sim_seconds!r}")
        if self.feedback is not None and self.feedback != agent_type.feedback:
            raise ValueError(f"--feedback {self.feedback!r} contradicts agent type "
                             f"{self.agent_type!r}, whose feedback is {agent_type.feedback!r}")
        if self.workers is not None and (not isinstance(self.workers, int) or self.workers < 1):
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")
        if not (isinstance(self.window_s, (int, float)) and math.isfinite(self.window_s)
                and self.window_s > 0):
            raise ValueError(f"window_s must be > 0, got {self.window_s!r}")
        interval = self.window_push_interval_s
        if not (isinstance(interval, (int, float)) and math.isfinite(interval)
                and interval >= 0):
            raise ValueError(f"window_push_interval_s must be a number >= 0 (s), got "
                             f"{interval!r}")
        if interval and self.protocol == "paper":
            raise ValueError("window_push_interval_s is a robust-protocol option; paper "
                             "keeps the task's push timing (0)")
        scale = self.window_push_scale
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"window_push_scale must be a number > 0, got {scale!r}")
        if scale != 1 and self.protocol == "paper":
            raise ValueError("window_push_scale is a robust-protocol option; paper keeps "
                             "the task's push sizes (1)")
        if self.protocol == "paper" and (self.partner, self.validation_top_k, self.ranking,
                                         self.champion) != PAPER_FIXED:
            raise ValueError("partner, validation_top_k, ranking and champion are "
                             "robust-protocol options; paper pairs by index, validates "
                             "nothing and ranks by the critic alone")
        if self.fuzzy_surface != "free" and (self.protocol != "robust"
                                             or agent_type.actor != "fuzzy"):
            raise ValueError(f"fuzzy_surface {self.fuzzy_surface!r} is a robust-protocol option "
                             f"of the fuzzy actors; agent type {self.agent_type!r} under "
                             f"--protocol {self.protocol} keeps 'free'")
        if self.start != "table3" and (self.protocol != "robust"
                                       or agent_type.actor not in ("fuzzy", "linear")
                                       or agent_type.learning != "ga"):
            raise ValueError(f"start {self.start!r} is a robust-protocol option of the "
                             f"population-searched fuzzy and linear actors; agent type "
                             f"{self.agent_type!r} under --protocol {self.protocol} keeps "
                             f"'table3'")
        from biped_marl.workers.training.validation import QUALITY_RULES
        if not floor_given and self.champion not in QUALITY_RULES:
            object.__setattr__(self, "champion_floor", "none")  # the type's floor needs one
        if self.champion_floor != "none" and (self.protocol != "robust"
                                              or self.champion not in QUALITY_RULES):
            raise ValueError(f"champion_floor {self.champion_floor!r} applies to the robust "
                             f"protocol's champion rules {', '.join(QUALITY_RULES)}; "
                             f"champion {self.champion!r} under --protocol {self.protocol} "
                             f"keeps 'none'")
        if self.champion == "sufficient" and self.champion_floor != "start":
            raise ValueError(f"champion 'sufficient' sets its tracking bar from the start "
                             f"pair's validation record and needs --champion-floor start, "
                             f"got {self.champion_floor!r}")
        if not isinstance(self.confirmation_seeds, int) or self.confirmation_seeds < 0:
            raise ValueError(f"confirmation_seeds must be an integer >= 0, got "
                             f"{self.confirmation_seeds!r}")
        if self.confirmation_seeds and self.champion_floor != "start":
            raise ValueError(f"confirmation_seeds {self.confirmation_seeds} confirms a "
                             f"challenger against the start pair and needs "
                             f"--champion-floor start, got {self.champion_floor!r}")
        self._check_champion_shrink(agent_type)
        if not isinstance(self.stop_on_success, bool):
            raise ValueError(f"stop_on_success must be true or false, got "
                             f"{self.stop_on_success!r}")
        if not isinstance(self.max_generations, int) or self.max_generations < 1:
            raise ValueError(f"max_generations must be >= 1, got {self.max_generations!r}")
        if not isinstance(self.success_trials, int) or self.success_trials < 1:
            raise ValueError(f"success_trials must be an integer >= 1, got "
                             f"{self.success_trials!r}")
        if not (math.isfinite(self.max_walk_time_s) and self.max_walk_time_s > 0):
            raise ValueError(f"max_walk_time_s must be > 0, got {self.max_walk_time_s!r}")
        if self.champion == "sturdy":
            from biped_marl.workers.training.push_validation import longest_push_walk_s
            if self.max_walk_time_s < longest_push_walk_s():
                raise ValueError(f"champion 'sturdy' walks pushes for up to "
                                 f"{longest_push_walk_s():.2f} s; max_walk_time_s must be at "
                                 f"least that, got {self.max_walk_time_s!r}")
        if self.ranking == "graded-pushes":
            from biped_marl.workers.training.push_grade import longest_grade_walk_s
            if self.pairing != "coevolution":
                raise ValueError("ranking 'graded-pushes' grades each agent's genome beside "
                                 "its partner; it needs pairing 'coevolution', got "
                                 f"{self.pairing!r}")
            if self.max_walk_time_s < longest_grade_walk_s():
                raise ValueError(f"ranking 'graded-pushes' walks pushes for up to "
                                 f"{longest_grade_walk_s():.2f} s; max_walk_time_s must be "
                                 f"at least that, got {self.max_walk_time_s!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        from biped_marl.tasks import PRESETS
        if self.disturbances not in PRESETS:
            raise ValueError(f"disturbances must be one of {sorted(PRESETS)}, got "
                             f"{self.disturbances!r}")
        self.ga_config()  # population and probabilities
        env_config_from_dict(self.env_config_dict())  # the env the workers will build

    def _check_champion_shrink(self, agent_type) -> None:
        """champion_shrink: a number in (0, 1]; below 1 only where a search has a start."""
        f = self.champion_shrink
        if isinstance(f, bool) or not (isinstance(f, (int, float)) and math.isfinite(f)
                                       and 0 < f <= 1):
            raise ValueError(f"champion_shrink must be a number in (0, 1] (1: the champion "
                             f"itself), got {f!r}")
        if f != 1 and (self.protocol != "robust" or agent_type.learning != "ga"
                       or agent_type.actor not in ("fuzzy", "linear")):
            raise ValueError(f"champion_shrink {f!r} shrinks a champion toward its search's "
                             f"start: a robust-protocol option of the population-searched "
                             f"fuzzy and linear actors; agent type {self.agent_type!r} under "
                             f"--protocol {self.protocol} keeps 1")

    @property
    def agent_spec(self):
        """The AgentType named by ``agent_type`` (actor, critic, search, feedback)."""
        return get_agent_type(self.agent_type)

    @property
    def actor_kind(self) -> str:
        """The actor kind the run's genomes decode into (``fuzzy_surface`` applied)."""
        return actor_kind(self.agent_spec, self.fuzzy_surface)

    def ga_config(self) -> GAConfig:
        """The GA's parameters (validated by GAConfig)."""
        return GAConfig(population=self.population,
                        crossover_probability=self.crossover_probability,
                        mutation_probability=self.mutation_probability,
                        mutation_range=self.mutation_range, init_noise=self.init_noise)

    def env_config_dict(self) -> dict:
        """Plain dict from which every worker builds the same env."""
        from biped_marl.tasks import PRESETS
        return {"feedback": self.agent_spec.feedback,
                "disturbances": PRESETS[self.disturbances].to_dict(),
                "control_hz": self.control_hz, "max_walk_time_s": self.max_walk_time_s}

    def window_disturbances_dict(self) -> dict | None:
        """Disturbance ranges of the GA's windows, or None for the task's own."""
        from biped_marl.tasks import PRESETS
        if not self.window_push_interval_s and self.window_push_scale == 1:
            return None
        ranges = PRESETS[self.disturbances].to_dict()
        if self.window_push_interval_s:
            spacing = (self.window_push_interval_s / 2, float(self.window_push_interval_s))
            ranges["push_first_s"] = spacing
            ranges["push_interval_s"] = spacing
        if self.window_push_scale != 1:
            ranges["push_impulse_ns"] = tuple(self.window_push_scale * v
                                              for v in ranges["push_impulse_ns"])
        return ranges

    def to_dict(self) -> dict:
        """Plain dict, for config.json."""
        return asdict(self)

    def command(self) -> list[str]:
        """The equivalent ``gafrl-train`` command line (every field that is not its default)."""
        declared = {f.name: f.default for f in fields(TrainConfig)}
        resolved = TrainConfig(agent_type=self.agent_type, protocol=self.protocol)
        argv = ["gafrl-train"]
        for name, value in self.to_dict().items():
            if name in FLAG_NAMES:
                if value != getattr(resolved, name):
                    argv.append(FLAG_NAMES[name] if value is False else STOP_FLAG)
                continue
            if value is None or value == declared[name] or value == getattr(resolved, name):
                if name not in ("agent_type", "protocol", "seed", "out"):
                    continue
            argv += [option_name(name), str(value)]
        return argv

    def pool_workers(self) -> int | None:
        """Actors to start: ``workers``, else 2 locally or None (the cluster's CPUs)."""
        if self.workers is not None:
            return self.workers
        return None if self.address else 2

    def result_affecting(self) -> dict:
        """The fields a resume must keep: all but where and how the run executes, and the
        generation limit (a stopped run may be resumed to go further)."""
        return {k: v for k, v in self.to_dict().items() if k not in NON_RESULT_FIELDS}

