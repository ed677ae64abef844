"""The pool tasks of evaluation: a task is ``(name, kwargs)``, ``name`` a function of
``workers.evaluation.rollouts`` that an actor calls as ``function(env, **kwargs)``
(``workers.pool.ray_pool.TASK_MODULE``)."""

from __future__ import annotations

import hashlib
import pickle


def make_rollout_task(actor_kind, genomes: dict, critics: dict, seed: int, max_time_s: float,
                      index: int, record: bool = False, disturbances: dict | None = None,
                      keep_transitions: bool = True) -> tuple:
    """The pool task of one walk (``evaluation.rollout``): ``genomes`` (agent -> genome) of
    ``actor_kind`` (one kind, or agent -> kind) with the frozen ``critics``, from ``seed`` for
    up to ``max_time_s`` s; ``disturbances`` overrides the task's ranges; ``record`` keeps the
    ZMP trace; without ``keep_transitions`` no transitions are shipped back."""
    kwargs = {"actor_kind": actor_kind, "genomes": genomes, "critics": critics,
              "seed": seed, "max_time_s": max_time_s, "index": index, "record": record}
    if disturbances is not None:
        kwargs["disturbances"] = disturbances
    if not keep_transitions:  # a walk no critic learns from: do not ship its transitions
        kwargs["keep_transitions"] = False
    return ("rollout", kwargs)


def task_key(task: tuple) -> bytes:
    """A task's identity (its function, every argument and its index): two tasks with the
    same key give the same result, so a result computed ahead stands for a later task."""
    return hashlib.sha256(pickle.dumps(task, protocol=4)).digest()
