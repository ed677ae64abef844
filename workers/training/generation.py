"""What a fitness protocol gets and gives in one generation, and the rollout task it builds.

The training loop hands a protocol a :class:`GenerationContext` and takes back a
:class:`GenerationOutcome`; neither knows how the other works (``workers.training.protocols``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from biped_marl.workers.evaluation.tasks import make_rollout_task


@dataclass
class GenerationContext:
    """What a protocol may use in one generation."""

    config: object
    """The run's TrainConfig."""
    generation: int
    """0-based generation index."""
    actor_kind: str
    """Actor kind of both agents' genomes."""
    map: object
    """``map(tasks, on_result=None)``: runs a list of pool tasks, returning results in task
    order; ``on_result(index, result)``, if given, is told each result as it comes in."""
    incumbent: dict
    """The champion pair so far (agent -> genome)."""
    memory: dict
    """Protocol state carried across generations and checkpoints (plain data)."""
    learn: object
    """``learn(critic, transitions)``: TD updates in order."""
    stream: object = None
    """``stream()``: a pool TaskStream (context manager) for the validation race; None: a
    SequentialStream on ``map``, one walk at a time."""
    workers: int = 1
    """Workers of the pool: how far ahead the validation race queues its walks (it changes
    no result, only how busy the workers are kept)."""
    next_population: object = None
    """``next_population(fitness)``: the populations (agent -> array) the searches will ask
    for next generation once told ``fitness``, for work ahead; None: no next generation."""
    beside: object = None
    """``beside(work)``: start the driver's ``work()`` (no argument, no result) beside the
    pool's tasks and return a handle whose ``join()`` waits for it and gives its duration
    (s); None: ``run_beside``, a thread."""
    ahead: dict = field(default_factory=dict)
    """Results of this generation's tasks that the last one computed ahead
    (``tasks.task_key`` -> result); whoever runs such a task takes (pops) its result here."""
    learner: object = None
    """``learner(learn, critics, agents, keys)``: TD updates of windows that run as the
    windows come in (``learning_ahead.StreamingLearner``'s interface); None: that class."""
    learning_ahead: object = None
    """The last generation's learner of this generation's windows, if it started one."""

    def run_beside(self, work) -> "BesideWork":
        """``work`` started through ``beside`` (a thread when it is None)."""
        return (self.beside or run_beside)(work)

    def stream_learning(self, critics: dict, agents: list[str], keys: list):
        """A learner (``learner``, or a StreamingLearner thread) of windows ``keys`` on
        ``critics`` with the run's TD update; ``agents[n]`` learns from window n."""
        from biped_marl.workers.training.learning_ahead import StreamingLearner

        return (self.learner or StreamingLearner)(self.learn, critics, agents, keys)


class BesideWork:
    """Driver work running in a thread beside the pool's tasks (``run_beside``)."""

    def __init__(self, work) -> None:
        import threading

        self.error: BaseException | None = None
        self.duration_s = 0.0
        self._thread = threading.Thread(target=self._run, args=(work,), daemon=True)
        self._thread.start()

    def _run(self, work) -> None:
        import time

        t0 = time.perf_counter()
        try:
            work()
        except BaseException as error:  # handed to join(), on the caller's thread
            self.error = error
        self.duration_s = time.perf_counter() - t0

    @property
    def done(self) -> bool:
        """Whether the work has finished (``join`` then returns at once)."""
        return not self._thread.is_alive()

    def join(self) -> float:
        """Wait for the work; its duration (s); its exception re-raised here."""
        self._thread.join()
        if self.error is not None:
            raise self.error
        return self.duration_s


def run_beside(work) -> BesideWork:
    """Run ``work()`` in a thread beside the pool's tasks. The work must touch nothing the
    caller touches until ``join()`` (the robust protocol's TD updates use the critics, the
    race only their frozen copies), so results never depend on the interleaving."""
    return BesideWork(work)


@dataclass
class GenerationOutcome:
    """What a generation gives the training loop."""

    fitness: dict
    """agent -> (P,) fitness for ``GA.tell`` (higher is better)."""
    champion: dict
    """agent -> genome of the new champion pair."""
    row: dict
    """generations.csv fields of this generation (the loop adds the running totals)."""
    success: bool
    """Whether the run has succeeded this generation."""
    steps: int
    """Control steps simulated."""
    episodes: int
    """Walks started."""
    trace: dict | None = None
    """A ZMP trace of the champion, if one was recorded."""
    timings: dict = field(default_factory=dict)
    """Wall-time split (s)."""
    ahead: dict = field(default_factory=dict)
    """Results of the next generation's tasks computed ahead (``tasks.task_key`` ->
    result); the loop's next ``map`` takes them instead of running those tasks again."""
    learning_ahead: object = None
    """A learner of the next generation's windows (``GenerationContext.learning_ahead``)."""


class FitnessProtocol(Protocol):
    """What the training loop needs of a fitness protocol (``workers.training.protocols.PROTOCOLS``)."""

    name: str
    """The ``--protocol`` name."""
    columns: list
    """The protocol's own generations.csv columns, after the common ones."""

    def generation(self, ctx: GenerationContext, pops: dict, critics: dict
                   ) -> GenerationOutcome:
        """Run one generation: rollouts, one fitness per genome per agent, the critics' TD
        updates (through ``ctx.learn``) and the champion."""


def rollout_task(ctx: GenerationContext, genomes: dict, critics: dict, seed: int,
                  max_time_s: float, index: int, record: bool = False,
                  disturbances: dict | None = None, keep_transitions: bool = True) -> tuple:
    """:func:`make_rollout_task` for the generation's actor kind."""
    return make_rollout_task(ctx.actor_kind, genomes, critics, seed, max_time_s, index,
                             record, disturbances, keep_transitions)
