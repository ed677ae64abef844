"""Training configuration, validated before Ray starts, and the env config that workers build."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from agents.agent_types import get_agent_type
from agents.ga import GAConfig
from agents.paper import CROSSOVER_PROBABILITY, MUTATION_PROBABILITY, POPULATION


@dataclass(frozen=True)
class TrainConfig:
    """One training run (the ``gafrl-train`` CLI parses into this)."""

    agent: str = "gafrl-c"
    """Agent type: garl, gafrl-a, gafrl-b, gafrl-c, frl-nn, frl-a, frl-b or frl-c."""
    seed: int = 0
    """Run seed: every random stream of the run derives from it."""
    workers: int | None = None
    """Ray actors, each holding one env; None: 2 on a local Ray, the cluster's CPUs when
    joining one."""
    address: str | None = None
    """Existing Ray cluster to join (host:port or "auto"); None starts a local Ray."""
    population: int = POPULATION
    """GA population per agent (paper: 100)."""
    window_s: float = 6.0
    """GA evaluation window W (s): five gait cycles of 1.2 s. It must outlast the time in
    which a poor balance law falls (about 5 s with no correction, README); with two cycles,
    the GA bred champions that fell just after the window."""
    max_generations: int = 100
    """Stop after this many iterations if no success came first."""
    out: str = "results/run"
    """Output directory."""
    crossover_probability: float = CROSSOVER_PROBABILITY
    """GA crossover probability (paper: 0.9)."""
    mutation_probability: float = MUTATION_PROBABILITY
    """GA mutation probability (paper: 0.1)."""
    feedback: str | None = None
    """Evaluative feedback; None takes the agent type's. A contradiction is an error."""
    disturbances: str = "default"
    """Disturbance preset of the env: default, hard or none."""
    control_hz: int = 60
    """Env control rate (Hz)."""
    max_walk_time_s: float = 120.0
    """Length of a champion trial and the success criterion (s)."""
    critics_learn_from_champion: bool = True
    """Whether the critics also learn from each champion trial."""
    success_trials: int = 1
    """Champion trials per iteration, each from its own seed; the iteration succeeds only if
    every one does. The paper's protocol is 1 (GA types only; an FRL iteration is one trial)."""
    stop_on_success: bool = True
    """Stop at the first successful iteration (the paper's protocol)."""
    held_out_seeds: int = 10
    """Held-out seeds on which the final champion is evaluated."""
    frl_learning_rate: float = 0.01
    """η of the FRL actor update."""
    sam_sigma_deg: float = 1.0
    """σ0 of the SAM (FRL only; GA evaluation is deterministic)."""

    def __post_init__(self) -> None:
        agent_type = get_agent_type(self.agent)  # raises on an unknown type
        if self.feedback is not None and self.feedback != agent_type.feedback:
            raise ValueError(f"--feedback {self.feedback!r} contradicts agent type "
                             f"{self.agent!r}, whose feedback is {agent_type.feedback!r}")
        if self.workers is not None and (not isinstance(self.workers, int) or self.workers < 1):
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")
        if not (isinstance(self.window_s, (int, float)) and math.isfinite(self.window_s)
                and self.window_s > 0):
            raise ValueError(f"window_s must be > 0, got {self.window_s!r}")
        if not isinstance(self.max_generations, int) or self.max_generations < 1:
            raise ValueError(f"max_generations must be >= 1, got {self.max_generations!r}")
        if not isinstance(self.success_trials, int) or self.success_trials < 1:
            raise ValueError(f"success_trials must be an integer >= 1, got "
                             f"{self.success_trials!r}")
        if not (math.isfinite(self.max_walk_time_s) and self.max_walk_time_s > 0):
            raise ValueError(f"max_walk_time_s must be > 0, got {self.max_walk_time_s!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        from biped_marl.tasks import PRESETS
        if self.disturbances not in PRESETS:
            raise ValueError(f"disturbances must be one of {sorted(PRESETS)}, got "
                             f"{self.disturbances!r}")
        self.ga_config()  # population and probabilities
        env_config_from_dict(self.env_config_dict())  # the env the workers will build

    @property
    def agent_type(self):
        """The AgentType named by ``agent``."""
        return get_agent_type(self.agent)

    def ga_config(self) -> GAConfig:
        """The GA's parameters (validated by GAConfig)."""
        return GAConfig(population=self.population,
                        crossover_probability=self.crossover_probability,
                        mutation_probability=self.mutation_probability)

    def env_config_dict(self) -> dict:
        """Plain dict from which every worker builds the same env."""
        from biped_marl.tasks import PRESETS
        return {"feedback": self.agent_type.feedback,
                "disturbances": PRESETS[self.disturbances].to_dict(),
                "control_hz": self.control_hz, "max_walk_time_s": self.max_walk_time_s}

    def to_dict(self) -> dict:
        """Plain dict, for config.json."""
        return asdict(self)

    def pool_workers(self) -> int | None:
        """Actors to start: ``workers``, else 2 locally or None (the cluster's CPUs)."""
        if self.workers is not None:
            return self.workers
        return None if self.address else 2

    def result_affecting(self) -> dict:
        """The fields a resume must keep: all but where and how the run executes, and the
        generation limit (a stopped run may be resumed to go further)."""
        return {k: v for k, v in self.to_dict().items()
                if k not in ("workers", "address", "out", "max_generations")}


def env_config_from_dict(data: dict):
    """Build the EnvConfig of ``TrainConfig.env_config_dict``."""
    from biped_marl.disturbances import DisturbanceConfig
    from biped_marl.env import EnvConfig

    return EnvConfig(feedback=data["feedback"],
                     disturbances=DisturbanceConfig.from_dict(data["disturbances"]),
                     control_hz=data["control_hz"], max_walk_time_s=data["max_walk_time_s"])
