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
logic or GAs. Its streams and its waiting (stall limit, deferred Ctrl-C) are in
``workers.pool.task_streams``.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import socket

from biped_marl.workers.pool.task_streams import (IN_FLIGHT, RESUBMIT_PAUSE_S, RESUBMITS, SequentialStream,
                           TaskStream, _unavailable_errors, _wait_one)

ACTOR_RESTARTS = 5
"""How often a dead actor is restarted."""
TASK_RETRIES = 5
"""How often an interrupted actor call is retried."""
LOCAL_START_ATTEMPTS = 3
"""How often a local Ray start is tried: on a loaded machine the raylet can miss Ray's 30 s
startup wait ("The current node timed out during startup")."""
JOIN_ATTEMPTS = 3
"""How often joining a cluster is tried: a head that just started, or one on a loaded
machine, can open its port before its GCS answers (Ray's ConnectionError)."""
JOIN_PAUSE_S = 5.0
"""Pause between two tries to join a cluster (s)."""
HEALTH_WAIT_S = 2.0
"""How long :meth:`WorkerPool.health` waits for the idle actors to answer (s)."""
TASK_MODULE = "biped_marl.workers.evaluation.rollouts"
"""The module whose functions a task ``(name, kwargs)`` names, each called as
``function(env, **kwargs)``; an actor imports it by name, so the pool imports no evaluation
code of its own."""

class _EvaluationActor:
    """Holds one env; runs batches of rollout or FRL-trial tasks in order."""

    def __init__(self, env_config_dict: dict) -> None:
        from biped_marl.env import BipedWalkEnv
        from biped_marl.workers.pool.envs import env_config_from_dict

        self.env = BipedWalkEnv(env_config_from_dict(env_config_dict))

    def pid(self) -> int:
        return os.getpid()

    def platform(self) -> dict:
        from biped_marl.workers.pool.platform_info import platform_info

        return platform_info()

    def run(self, batch: list) -> list:
        tasks = importlib.import_module(TASK_MODULE)
        out = []
        for name, kwargs in batch:
            function = getattr(tasks, name)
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


def _join_cluster(address: str) -> None:
    """Join the cluster at ``address``, retrying a join whose GCS did not answer
    (JOIN_ATTEMPTS, JOIN_PAUSE_S apart)."""
    import time

    import ray

    for attempt in range(1, JOIN_ATTEMPTS + 1):
        try:
            ray.init(address=address, log_to_driver=False)
            return
        except ConnectionError as error:
            ray.shutdown()
            if attempt == JOIN_ATTEMPTS:
                raise ConnectionError(f"could not join the Ray cluster at {address!r} in "
                                      f"{JOIN_ATTEMPTS} tries: {error}. Check that its head "
                                      f"is up (ray status --address {address})") from error
            print(f"joining the Ray cluster at {address} failed (attempt {attempt} of "
                  f"{JOIN_ATTEMPTS}: {error}); retrying in {JOIN_PAUSE_S:.0f} s", flush=True)
            time.sleep(JOIN_PAUSE_S)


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
                _join_cluster(self.address)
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

    def map(self, tasks: list[tuple[str, dict]], chunk: int | None = None,
            on_result=None) -> list:
        """Run every (function name, kwargs) task; return the results in task order.

        Work is handed out on demand: the tasks are cut into small chunks (``chunk`` tasks
        each, or the pool's batch size, or about a 16th of each actor's share), each actor
        holds at most two in flight, and whichever finishes first takes the next chunk.
        Results are placed by index, so they never depend on which actor ran what.
        ``on_result(index, result)``, if given, is told each result as its chunk comes in
        (in the order chunks finish), on this thread.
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
            if on_result is not None:
                for i in chunks[k]:
                    on_result(i, results[i])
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

    def map(self, tasks: list[tuple[str, dict]], chunk: int | None = None,
            on_result=None) -> list:
        """Run every task here, in order (``on_result(index, result)`` told of each)."""
        if self._actor is None:
            raise RuntimeError("InProcessPool.map() needs start() first")
        results = self._actor.run(list(tasks))
        for i, result in enumerate(results if on_result is not None else ()):
            on_result(i, result)
        return results

    def stream(self) -> "SequentialStream":
        """A :class:`SequentialStream` on :meth:`map`."""
        return SequentialStream(self.map)

    def worker_platforms(self) -> list[dict]:
        """This process's platform."""
        from biped_marl.workers.pool.platform_info import platform_info

        return [platform_info()]

    def close(self) -> None:
        """Close the env."""
        if self._actor is not None:
            self._actor.env.close()
            self._actor = None
