"""Chaos: kill the driver, a Ray worker and a cluster node at random moments, resume, lose nothing.

A small robust run (``RUN``) is trained once uninterrupted, timed, as the reference. Then:

- **driver kills**: the same command runs in its own process group and is SIGKILLed at a
  moment drawn from the chaos seed; the same command with ``--resume`` continues it, and is
  killed again, until the kills are made; a run that finishes first is compared and a fresh
  one started, so every kill lands on a live run;
- **worker kills**: a run on a local Ray in which a Ray worker process (an actor of the
  pool) is SIGKILLed at each drawn moment; the pool restarts it and the run goes on;
- **node kills**: a run on a ``ray.cluster_utils`` cluster (a head with no CPU, two 1-CPU
  nodes on this machine), from which a node is removed without a graceful exit at each drawn
  moment and a fresh one added.

Worker and node kills are drawn in the first half of a run (after its Ray is up); a run that
ends before its kills are made is compared and another one started.

Every finished run's ``generations.csv``, ``held_out.csv``, ``summary.json`` and
``policy.json`` are compared byte for byte with the reference. Each kill is reported with
where it landed, read from the run folder at that moment: before the first checkpoint, in a
generation's windows or its validation race (told apart by the time since the last
checkpoint against the previous generation's split in ``timings.csv``), while a resumed
process has not yet ended a generation (Ray starting, the stopped generation redone), in the
held-out evaluation, while writing (a ``.tmp`` file present), or after the end.

Run: ``python benchmarks/chaos.py --seed 0`` (``--driver-kills 10 --worker-kills 5
--node-kills 2`` by default; ``--out`` keeps the folders, else a temporary one is removed).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

RUN = ["--agent", "gafrl-a", "--seed", "9", "--workers", "2", "--protocol", "robust",
       "--population", "8", "--window-s", "2.0", "--max-generations", "10", "--scenarios", "2",
       "--validation-seeds", "2", "--max-walk-time-s", "6", "--held-out-seeds", "2",
       "--keep-going", "--quiet"]
"""The run every kill lands on (about 45 s on 2 quiet cores)."""
COMPARED = ("generations.csv", "held_out.csv", "summary.json", "policy.json")
"""The files that must be the reference's bytes."""
CHAOS_PURPOSE = 2000
"""SeedSequence entropy of the kill moments, beside the chaos seed (no training stream)."""


@dataclass(frozen=True)
class ChaosConfig:
    """One chaos benchmark."""

    seed: int = 0
    """Chaos seed: the kill moments derive from it."""
    driver_kills: int = 10
    """SIGKILLs of the driver's process group, each followed by the same command's resume."""
    worker_kills: int = 5
    """SIGKILLs of a Ray worker process, in one run."""
    node_kills: int = 2
    """Nodes removed from a ray.cluster_utils cluster, in one run."""
    timeout_s: float = 900.0
    """Longest wait for one process (s)."""
    run_options: tuple[str, ...] = ()
    """gafrl-train options after ``RUN``'s, which they override (a shorter run for tests)."""


RUN_OPTIONS: list[str] = []
"""``ChaosConfig.run_options`` of the benchmark being run (set by ``run_chaos``)."""


def _train(out: Path, extra: list[str], env: dict | None = None) -> subprocess.Popen:
    command = [str(Path(sys.executable).parent / "gafrl-train"), *RUN, *RUN_OPTIONS,
               "--out", str(out), *extra]
    return subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=env)


def _wait(process: subprocess.Popen, timeout_s: float) -> None:
    _, err = process.communicate(timeout=timeout_s)
    if process.returncode != 0:
        raise RuntimeError(f"gafrl-train exited {process.returncode}: {err[-1500:]}")


def where(folder: Path, now: float, launched: float = 0.0) -> str:
    """Where a kill at wall time ``now`` landed, read from the run folder; ``launched`` is
    when the killed process started (a resumed one has written no checkpoint of its own
    until its first generation ends)."""
    import pandas as pd

    if list(folder.glob("*.tmp")):
        return "while writing"
    if (folder / "summary.json").exists():
        return "after the end"
    if (folder / "policy.json").exists():
        return "held-out evaluation"
    checkpoint = folder / "checkpoint.json"
    if not checkpoint.exists():
        return "before the first checkpoint"
    timings = pd.read_csv(folder / "timings.csv") if (folder / "timings.csv").exists() else None
    if checkpoint.stat().st_mtime < launched:
        return "resuming, before its first generation ended"
    since = now - checkpoint.stat().st_mtime
    if timings is None or "rollout_s" not in timings:
        return "in a generation"
    last = timings.iloc[-1]
    return ("in a generation's windows" if since < float(last["rollout_s"])
            else "in the validation race")


def _same(folder: Path, reference: Path) -> list[str]:
    """The compared files that differ from the reference's (missing ones included)."""
    return [n for n in COMPARED if not (folder / n).exists()
            or (folder / n).read_bytes() != (reference / n).read_bytes()]


def driver_chaos(root: Path, reference: Path, kills: int, wall_s: float,
                 rng: np.random.Generator, timeout_s: float) -> tuple[list[dict], list[str]]:
    """Kill the driver ``kills`` times, resuming after each; return the kills and the files
    any finished round got wrong."""
    made, wrong, round_ = [], [], 0
    folder = root / "driver-0"
    started = False
    while len(made) < kills:
        resume = ["--resume"] if started else []  # the same command after every kill
        started = True
        launched = time.time()
        process = _train(folder, resume)
        moment = float(rng.uniform(0.5, 0.6 * wall_s))
        try:
            process.wait(timeout=moment)
        except subprocess.TimeoutExpired:
            landed = where(folder, time.time(), launched)
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
            made.append({"kind": "driver", "round": round_, "at_s": moment, "where": landed})
            continue
        if process.returncode != 0:
            raise RuntimeError(f"gafrl-train exited {process.returncode}: "
                               f"{process.stderr.read()[-1500:]}")
        wrong += [f"{folder.name}/{n}" for n in _same(folder, reference)]
        round_ += 1
        folder, started = root / f"driver-{round_}", False
    if started:  # finish the last round
        _wait(_train(folder, ["--resume"]), timeout_s)
        wrong += [f"{folder.name}/{n}" for n in _same(folder, reference)]
    return made, wrong


def _ray_workers(marker: str) -> list[int]:
    """PIDs of the Ray worker processes (``ray::`` actors) of the Ray keeping its files in
    ``marker``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
            environ = (entry / "environ").read_bytes()
        except OSError:
            continue
        if cmdline.startswith(b"ray::") and b"EvaluationActor" in cmdline \
                and marker.encode() in environ:
            pids.append(int(entry.name))
    return sorted(pids)


def _await_start(folder: Path, process: subprocess.Popen, timeout_s: float) -> float:
    """Wait until the run has started (its config.json written, Ray up); the wall time then."""
    deadline = time.time() + timeout_s
    while not (folder / "config.json").exists():
        if process.poll() is not None or time.time() > deadline:
            raise RuntimeError(f"{folder}: the run never started (exit {process.poll()})")
        time.sleep(0.05)
    return time.time()


def _kill_rounds(root: Path, reference: Path, kind: str, kills: int, wall_s: float,
                 rng: np.random.Generator, timeout_s: float, start_run, kill_one
                 ) -> tuple[list[dict], list[str]]:
    """Runs started by ``start_run(folder)``, each killed by ``kill_one(round)`` at moments
    drawn in its first half after it started, a round after another until ``kills`` kills
    have landed on a live run; every finished round is compared with the reference."""
    made, wrong, round_ = [], [], 0
    while len(made) < kills:
        folder = root / f"{kind}-{round_}"
        launched = time.time()
        process = start_run(folder)
        try:
            started = _await_start(folder, process, timeout_s)
            left = kills - len(made)
            for moment in sorted(rng.uniform(0.05, 0.5, left) * wall_s):
                time.sleep(max(0.0, started + moment - time.time()))
                if process.poll() is not None:
                    break
                landed = where(folder, time.time(), launched)
                if not kill_one(round_):
                    break
                made.append({"kind": kind, "round": round_, "at_s": float(moment),
                             "where": landed})
            _wait(process, timeout_s)
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
        wrong += [f"{folder.name}/{n}" for n in _same(folder, reference)]
        round_ += 1
    return made, wrong


def worker_chaos(root: Path, reference: Path, kills: int, wall_s: float,
                 rng: np.random.Generator, timeout_s: float) -> tuple[list[dict], list[str]]:
    """Kill a Ray worker ``kills`` times; return the kills and wrong files."""
    ray_dir = Path(tempfile.mkdtemp(prefix="bmc", dir="/tmp"))  # Ray's socket paths stay short
    env = {**os.environ, "RAY_TMPDIR": str(ray_dir)}

    def kill_one(_round: int) -> bool:
        victims = _ray_workers(str(ray_dir))
        if victims:
            os.kill(victims[int(rng.integers(len(victims)))], signal.SIGKILL)
        return bool(victims)

    try:
        return _kill_rounds(root, reference, "worker", kills, wall_s, rng, timeout_s,
                            lambda folder: _train(folder, [], env=env), kill_one)
    finally:
        shutil.rmtree(ray_dir, ignore_errors=True)


def node_chaos(root: Path, reference: Path, kills: int, wall_s: float,
               rng: np.random.Generator, timeout_s: float) -> tuple[list[dict], list[str]]:
    """Remove a cluster node ``kills`` times (a fresh one joins each time); return the kills
    and wrong files."""
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0,
                                                            "include_dashboard": False})
    try:
        nodes = [cluster.add_node(num_cpus=1) for _ in range(2)]
        cluster.wait_for_nodes()

        def kill_one(_round: int) -> bool:
            victim = nodes.pop(int(rng.integers(len(nodes))))
            cluster.remove_node(victim, allow_graceful=False)
            nodes.append(cluster.add_node(num_cpus=1))
            return True

        env = {**os.environ, "RAY_ADDRESS": ""}
        return _kill_rounds(root, reference, "node", kills, wall_s, rng, timeout_s,
                            lambda folder: _train(folder, ["--address", cluster.address],
                                                  env=env), kill_one)
    finally:
        cluster.shutdown()


def run_chaos(config: ChaosConfig, root: Path) -> dict:
    """The reference, then the three kinds of kills; the kills made and the verdict."""
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, CHAOS_PURPOSE]))
    RUN_OPTIONS[:] = list(config.run_options)
    reference = root / "reference"
    started = time.time()
    _wait(_train(reference, []), config.timeout_s)
    wall_s = time.time() - started
    kills, wrong = [], []
    for kind, count in ((driver_chaos, config.driver_kills),
                        (worker_chaos, config.worker_kills), (node_chaos, config.node_kills)):
        if count:
            made, bad = kind(root, reference, count, wall_s, rng, config.timeout_s)
            kills += made
            wrong += bad
    return {"reference_wall_s": wall_s, "kills": kills, "wrong": wrong,
            "identical": not wrong}


def report(result: dict, config: ChaosConfig) -> str:
    """The kills, where they landed, and the verdict, as plain lines."""
    import pandas as pd

    kills = pd.DataFrame(result["kills"], columns=["kind", "round", "at_s", "where"])
    lines = [f"chaos seed {config.seed}: reference run {result['reference_wall_s']:.1f} s wall"]
    for kind in ("driver", "worker", "node"):
        mine = kills[kills["kind"] == kind]
        places = ", ".join(f"{w} {n}" for w, n in mine["where"].value_counts().items())
        lines.append(f"  {kind} kills: {len(mine)} ({places or 'none'})")
    for k in result["kills"]:
        lines.append(f"    {k['kind']:>6} kill, run {k['round']}, {k['at_s']:5.1f} s in: "
                     f"{k['where']}")
    lines.append("  verdict: " + ("byte-identical to the uninterrupted run" if
                                  result["identical"] else f"DIFFERS: {result['wrong']}"))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--driver-kills", type=int, default=ChaosConfig.driver_kills)
    p.add_argument("--worker-kills", type=int, default=ChaosConfig.worker_kills)
    p.add_argument("--node-kills", type=int, default=ChaosConfig.node_kills)
    p.add_argument("--out", type=Path, default=None, help="keep the run folders here")
    ns = p.parse_args(argv)
    for name in ("seed", "driver_kills", "worker_kills", "node_kills"):
        if getattr(ns, name) < 0:
            p.error(f"--{name.replace('_', '-')} must be >= 0, got {getattr(ns, name)}")
    config = ChaosConfig(ns.seed, ns.driver_kills, ns.worker_kills, ns.node_kills)
    root = ns.out or Path(tempfile.mkdtemp(prefix="chaos"))
    if ns.out and root.exists() and any(root.iterdir()):
        p.error(f"--out {str(root)!r} is not empty; the benchmark needs a fresh folder")
    try:
        result = run_chaos(config, root)
    finally:
        if ns.out is None:
            shutil.rmtree(root, ignore_errors=True)
    print(report(result, config))
    return 0 if result["identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
