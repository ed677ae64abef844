"""The Ray worker pool: actors that each hold a persistent env and run batches of rollouts.

- The embedded default is a **fresh local Ray** with ``ray.init(address="local",
  num_cpus=workers)``, so a cluster already running on the machine is never joined by
  accident. With an ``address`` (or ``RAY_ADDRESS``) it joins that cluster instead and passes
  no ``num_cpus``.
- A call evaluates a list of tasks. Tasks are batched in small chunks per actor call and
  handed out on demand (an idle actor takes the next chunk), and results are placed **by
  index**, never by completion order.
- Fault tolerance: actors restart when their process dies (``max_restarts``) and Ray retries
  the interrupted calls (``max_task_retries``). Every task is a pure function of its inputs,
  so a redone task gives the same result.

The pool knows tasks only as (function name, keyword arguments); it knows nothing of fuzzy
logic or GAs.
"""

from __future__ import annotations

import contextlib
import os
import socket

ACTOR_RESTARTS = 5
"""How often a dead actor is restarted."""
TASK_RETRIES = 5
"""How often an interrupted actor call is retried."""
LOCAL_START_ATTEMPTS = 3
"""How often a local Ray start is tried: on a loaded machine the raylet can miss Ray's 30 s
startup wait ("The current node timed out during startup")."""
IN_FLIGHT = 2
"""Chunks queued on each actor at once: one running, one ready to start."""
POLL_S = 0.5
"""How often a wait for results wakes to check for a deferred Ctrl-C (s)."""
STALL_S = 900.0
"""Longest wait for any result (s): longer, and the pool gives up with an error naming what
it waited for (a run stays resumable from its last checkpoint). A chunk of 120 s walks takes
seconds; only a cluster that lost the CPUs the actors need waits this long."""
RESUBMITS = 10
"""How often one chunk is handed out again after its actor became unavailable (a lost node,
an actor restarting elsewhere), on top of Ray's own task retries."""
HEALTH_WAIT_S = 2.0
"""How long :meth:`WorkerPool.health` waits for the idle actors to answer (s)."""
RESUBMIT_PAUSE_S = 1.0
"""Pause before a chunk is handed out again (s): time for Ray to restart the actor."""
_interrupt = {"requested": False}


def defer_interrupts() -> None:
    """Make Ctrl-C (SIGINT) raise KeyboardInterrupt only between Ray calls of the pool, never
    inside one: a KeyboardInterrupt raised inside a Ray call could leave Ray unable to shut
    down. A second Ctrl-C interrupts at once. For the CLIs' main thread."""
    import signal

    def handler(signum, frame):
        _interrupt["requested"] = True
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a second one: at once

    signal.signal(signal.SIGINT, handler)


def _check_interrupt() -> None:
    if _interrupt["requested"]:
        _interrupt["requested"] = False
        raise KeyboardInterrupt


def _wait_one(refs: list, stall_s: float | None = None) -> list:
    """The first of ``refs`` to finish; RuntimeError naming the wait after ``stall_s``."""
    import time

    import ray

    limit = STALL_S if stall_s is None else stall_s
    started = time.monotonic()
    while True:
        _check_interrupt()
        ready, _ = ray.wait(refs, num_returns=1, timeout=POLL_S)
        if ready:
            return ready
        if time.monotonic() - started > limit:
            raise RuntimeError(
                f"the worker pool waited {limit:.0f} s for any of {len(refs)} pending task "
                f"chunks and none finished: the cluster has likely lost the CPUs its actors "
                f"need (a node left and none replaced it). The last finished generation is "
                f"checkpointed; continue with --resume once the cluster has the CPUs")


def _unavailable_errors() -> tuple:
    """The Ray errors after which a chunk is handed out again: its actor is restarting or
    its node is gone."""
    import ray.exceptions as e

    return tuple(getattr(e, n) for n in ("ActorUnavailableError", "RayActorError",
                                         "NodeDiedError") if hasattr(e, n))


class _EvaluationActor:
    """Holds one env; runs batches of rollout or FRL-trial tasks in order."""

    def __init__(self, env_config_dict: dict) -> None:
        from biped_marl.env import BipedWalkEnv
        from biped_marl.workers.config import env_config_from_dict

        self.env = BipedWalkEnv(env_config_from_dict(env_config_dict))

    def pid(self) -> int:
        return os.getpid()

    def platform(self) -> dict:
        from biped_marl.workers.platform_info import platform_info

        return platform_info()

    def run(self, batch: list) -> list:
        from biped_marl.workers import evaluation

        out = []
        for name, kwargs in batch:
            function = getattr(evaluation, name)
            out.append(function(self.env, **kwargs))
        return out


def check_address(address: str, timeout_s: float = 3.0) -> None:
    """Raise ValueError unless ``host:port`` accepts TCP connections ("auto" is trusted)."""
    if address in ("auto", "local"):
        return
    target = address.split("://")[-1]
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--address must be 'auto' or host:port, got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise ValueError(f"--address {address!r} is unreachable: {exc}") from exc


def _start_local_ray(num_cpus: int) -> None:
    """Start a fresh local Ray, retrying a start that timed out (LOCAL_START_ATTEMPTS)."""
    import ray

    for attempt in range(1, LOCAL_START_ATTEMPTS + 1):
        try:
            ray.init(address="local", num_cpus=num_cpus, include_dashboard=False,
                     log_to_driver=False)
            return
        except Exception as error:  # Ray raises a bare Exception for this
            if "timed out during startup" not in str(error) or attempt == LOCAL_START_ATTEMPTS:
                raise
            ray.shutdown()
            print(f"local Ray start timed out (attempt {attempt} of {LOCAL_START_ATTEMPTS});"
                  f" retrying", flush=True)


@contextlib.contextmanager
def shared_local_ray(num_cpus: int | None, address: str | None):
    """One local Ray for every pool opened inside (each pool then joins it and leaves it up),
    shut down on the way out; a no-op with a cluster ``address`` or a Ray already running.
    Saves a Ray start and stop per run where many runs follow each other."""
    import ray

    if address or ray.is_initialized():
        yield
        return
    _start_local_ray(num_cpus or 2)
    try:
        yield
    finally:
        ray.shutdown()


class WorkerPool:
    """N Ray actors with persistent envs. Use as a context manager."""

    def __init__(self, env_config_dict: dict, workers: int | None = 2,
                 address: str | None = None, batch_size: int | None = None) -> None:
        if workers is not None and (not isinstance(workers, int) or workers < 1):
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.env_config_dict = env_config_dict
        self.requested_workers = workers
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        if self.address:
            check_address(self.address)
        self.batch_size = batch_size
        self.actors: list = []
        self.events: list[str] = []
        """What the pool lived through (actors unavailable, chunks handed out again), for
        the progress line."""
        self._owns_ray = False
        self._pids: list = []
        self._nodes: set | None = None

    def __enter__(self) -> "WorkerPool":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Start (or join) Ray and create the actors."""
        import ray

        if not ray.is_initialized():
            if self.address:
                ray.init(address=self.address, log_to_driver=False)
            else:
                _start_local_ray(self.requested_workers or 2)
            self._owns_ray = True
        workers = self.requested_workers or max(int(ray.cluster_resources().get("CPU", 1)), 1)
        remote = ray.remote(num_cpus=1, max_restarts=ACTOR_RESTARTS,
                            max_task_retries=TASK_RETRIES)(_EvaluationActor)
        self.actors = [remote.remote(self.env_config_dict) for _ in range(workers)]
        self._pids = ray.get([a.pid.remote() for a in self.actors])
        self._nodes = {n["NodeID"] for n in ray.nodes() if n.get("Alive")}

    @property
    def size(self) -> int:
        """Number of actors."""
        return len(self.actors)

    def pids(self) -> list[int]:
        """Process ids of the actors (for fault-injection tests)."""
        import ray

        return ray.get([a.pid.remote() for a in self.actors])

    def health(self, timeout_s: float = HEALTH_WAIT_S) -> str:
        """"workers A/N alive" for the progress line; a node that left or joined the cluster
        and an actor that came back with a new process since the last call go to
        :attr:`events`. Call between pool calls (the actors are idle then)."""
        import ray

        nodes = {n["NodeID"] for n in ray.nodes() if n.get("Alive")}
        if self._nodes is not None:
            for node in sorted(self._nodes - nodes):
                self.events.append(f"node {node[:8]} left the cluster")
            for node in sorted(nodes - self._nodes):
                self.events.append(f"node {node[:8]} joined the cluster")
        self._nodes = nodes
        refs = [a.pid.remote() for a in self.actors]
        ready, _ = ray.wait(refs, num_returns=len(refs), timeout=timeout_s)
        ready_set = set(ready)
        alive = 0
        for k, ref in enumerate(refs):
            if ref not in ready_set:
                continue
            try:
                pid = ray.get(ref)
            except _unavailable_errors():
                continue
            alive += 1
            if self._pids[k] is not None and pid != self._pids[k]:
                self.events.append(f"worker {k} restarted (process {self._pids[k]} → {pid})")
            self._pids[k] = pid
        return f"workers {alive}/{len(refs)} alive"

    def worker_platforms(self) -> list[dict]:
        """Each distinct worker platform (CPU model, numpy SIMD level, dispatch variables)."""
        import ray

        seen: list[dict] = []
        for info in ray.get([a.platform.remote() for a in self.actors]):
            if info not in seen:
                seen.append(info)
        return seen

    def map(self, tasks: list[tuple[str, dict]], chunk: int | None = None) -> list:
        """Run every (function name, kwargs) task; return the results in task order.

        Work is handed out on demand: the tasks are cut into small chunks (``chunk`` tasks
        each, or the pool's batch size, or about a 16th of each actor's share), each actor
        holds at most two in flight, and whichever finishes first takes the next chunk.
        Results are placed by index, so they never depend on which actor ran what.
        """
        import ray

        if not self.actors:
            raise RuntimeError("WorkerPool.map() needs start() first")
        n = len(tasks)
        if n == 0:
            return []
        per_call = chunk or self.batch_size or max(1, n // (IN_FLIGHT * 4 * self.size))
        chunks = [list(range(i, min(i + per_call, n))) for i in range(0, n, per_call)]
        results: list = [None] * n
        pending: dict = {}
        queue = iter(range(len(chunks)))

        def submit(actor) -> None:
            k = next(queue, None)
            if k is not None:
                ref = actor.run.remote([tasks[i] for i in chunks[k]])
                pending[ref] = (k, actor)

        for _ in range(IN_FLIGHT):
            for actor in self.actors:
                submit(actor)
        resubmits = [0] * len(chunks)
        while pending:
            ready = _wait_one(list(pending))
            k, actor = pending.pop(ready[0])
            try:
                values = ray.get(ready[0])
            except _unavailable_errors() as error:  # a lost node or a restarting actor
                resubmits[k] += 1
                if resubmits[k] > RESUBMITS:
                    raise RuntimeError(f"a task chunk failed {RESUBMITS} times on unavailable "
                                       f"actors; last error: {error}") from error
                self.events.append(f"actor unavailable ({type(error).__name__}); chunk "
                                   f"handed out again")
                import time
                time.sleep(RESUBMIT_PAUSE_S)
                pending[actor.run.remote([tasks[i] for i in chunks[k]])] = (k, actor)
                continue
            for i, value in zip(chunks[k], values):
                results[i] = value
            submit(actor)
        return results

    def stream(self) -> "TaskStream":
        """A :class:`TaskStream` on this pool's actors (use as a context manager)."""
        if not self.actors:
            raise RuntimeError("WorkerPool.stream() needs start() first")
        return TaskStream(self.actors)

    def close(self) -> None:
        """Kill the actors, and shut Ray down if this pool started it."""
        import ray

        for actor in self.actors:
            try:
                ray.kill(actor)
            except Exception:  # already dead
                pass
        self.actors = []
        if self._owns_ray and ray.is_initialized():
            ray.shutdown()
            self._owns_ray = False


class _TaskQueue:
    """The queue both streams share: (key, task) pairs, first in first out."""

    queue: list

    def drop(self, unwanted) -> int:
        """Remove the queued tasks whose key satisfies ``unwanted(key)``; return how many."""
        before = len(self.queue)
        self.queue = [(k, t) for k, t in self.queue if not unwanted(k)]
        return before - len(self.queue)


class TaskStream(_TaskQueue):
    """Tasks handed to idle actors one at a time, first queued first served; results are
    taken as they arrive, each with the key it was put with.

    For work whose next tasks depend on earlier results (the validation race): the caller
    may queue tasks it might not need and :meth:`drop` them while still queued. Whatever
    the caller decides must depend on the results, never on their arrival order. On a
    normal exit the stream waits for the tasks still running, so the actors are free
    afterwards; on an exception (Ctrl-C included) it waits for nothing.
    """

    def __init__(self, actors: list) -> None:
        self.actors = list(actors)
        self.queue: list = []  # (key, task), first in first out
        self.running: dict = {}  # ray ref -> (key, actor, task, times handed out again)
        self.load = {id(a): 0 for a in self.actors}

    def __enter__(self) -> "TaskStream":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:  # an error or Ctrl-C: wait for nothing; the pool's close kills the actors
            self.queue, self.running = [], {}

    def put(self, key, task: tuple[str, dict]) -> None:
        """Queue one (function name, kwargs) task under ``key``."""
        self.queue.append((key, task))
        self._fill()

    @property
    def pending(self) -> int:
        """Tasks queued or running."""
        return len(self.queue) + len(self.running)

    def next(self) -> tuple:
        """Wait for the next finished task; return (key, result)."""
        import ray

        if not self.running:
            raise RuntimeError("TaskStream.next() with no task queued or running")
        while True:
            ready = _wait_one(list(self.running))
            key, actor, task, tries = self.running.pop(ready[0])
            try:
                result = ray.get(ready[0])[0]
                break
            except _unavailable_errors() as error:  # a lost node or a restarting actor
                if tries >= RESUBMITS:
                    raise RuntimeError(f"a task failed {RESUBMITS} times on unavailable "
                                       f"actors; last error: {error}") from error
                import time
                time.sleep(RESUBMIT_PAUSE_S)
                self.running[actor.run.remote([task])] = (key, actor, task, tries + 1)
        self.load[id(actor)] -= 1
        self._fill()
        return key, result

    def _fill(self) -> None:
        """Hand queued tasks out: first one to every idle actor, then the second slots (so
        tasks put one at a time spread over the pool instead of filling the first actor)."""
        for level in range(IN_FLIGHT):
            for actor in self.actors:
                if self.queue and self.load[id(actor)] <= level:
                    key, task = self.queue.pop(0)
                    self.running[actor.run.remote([task])] = (key, actor, task, 0)
                    self.load[id(actor)] += 1

    def close(self) -> None:
        """Drop what is queued and wait for what is running."""
        import ray

        self.queue = []
        if self.running:
            ray.wait(list(self.running), num_returns=len(self.running))
            self.running = {}


class SequentialStream(_TaskQueue):
    """The :class:`TaskStream` interface on a plain ``map(tasks) -> results`` function: each
    :meth:`next` runs the first queued task alone (for contexts without a pool's actors)."""

    def __init__(self, run_tasks) -> None:
        self.run_tasks = run_tasks
        self.queue: list = []  # (key, task), first in first out

    def __enter__(self) -> "SequentialStream":
        return self

    def __exit__(self, *exc) -> None:
        self.queue = []

    def put(self, key, task: tuple[str, dict]) -> None:
        """Queue one (function name, kwargs) task under ``key``."""
        self.queue.append((key, task))

    @property
    def pending(self) -> int:
        """Tasks queued."""
        return len(self.queue)

    def next(self) -> tuple:
        """Run the first queued task; return (key, result)."""
        if not self.queue:
            raise RuntimeError("SequentialStream.next() with no task queued")
        key, task = self.queue.pop(0)
        return key, self.run_tasks([task])[0]


class InProcessPool:
    """The pool's interface (``map``, ``stream``, ``worker_platforms``, ``close``) on one env
    in this process, with no Ray: for tests and small scripts where workers add nothing.
    Results are the same bits as a WorkerPool's (every task is a pure function of its
    inputs)."""

    def __init__(self, env_config_dict: dict) -> None:
        self.env_config_dict = env_config_dict
        self._actor = None
        self.events: list[str] = []

    def __enter__(self) -> "InProcessPool":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Build the env."""
        if self._actor is None:
            self._actor = _EvaluationActor(self.env_config_dict)

    @property
    def size(self) -> int:
        """One worker: this process."""
        return 1

    def map(self, tasks: list[tuple[str, dict]], chunk: int | None = None) -> list:
        """Run every task here, in order."""
        if self._actor is None:
            raise RuntimeError("InProcessPool.map() needs start() first")
        return self._actor.run(list(tasks))

    def stream(self) -> "SequentialStream":
        """A :class:`SequentialStream` on :meth:`map`."""
        return SequentialStream(self.map)

    def worker_platforms(self) -> list[dict]:
        """This process's platform."""
        from biped_marl.workers.platform_info import platform_info

        return [platform_info()]

    def close(self) -> None:
        """Close the env."""
        if self._actor is not None:
            self._actor.env.close()
            self._actor = None
