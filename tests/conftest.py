"""Shared fixtures: short, undisturbed walks, and a suite that leaves no Ray state behind."""

import os
import shutil
import subprocess
import tempfile
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from biped_marl.disturbances import NO_DISTURBANCES, sample_episode
from biped_marl.gait import GaitConfig, plan_gait
from biped_marl.robot import BipedRobot, PhysicsConfig

GLOBAL_ADDRESS_FILE = Path(os.environ.get("RAY_TMPDIR", "/tmp")) / "ray" / "ray_current_cluster"
"""Where a plain ``ray.init()`` looks for a running cluster on this machine."""


def _address_file_state() -> bytes | None:
    return GLOBAL_ADDRESS_FILE.read_bytes() if GLOBAL_ADDRESS_FILE.exists() else None


def ray_processes(marker: str) -> list[int]:
    """PIDs of live processes whose command line mentions ``marker`` (a Ray temp dir)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            environ = (entry / "environ").read_bytes()
        except OSError:
            continue
        if marker in cmdline or marker.encode() in environ:
            pids.append(int(entry.name))
    return pids


def short_temp_dir() -> Path:
    """A fresh folder with a short path: Ray's socket paths must stay under 107 bytes, which
    pytest's own folders exceed. Callers remove it."""
    return Path(tempfile.mkdtemp(prefix="bm", dir="/tmp"))


def plain_ray_init_works(temp_dir: Path) -> subprocess.CompletedProcess:
    """Run a user's plain ``ray.init(num_cpus=1)`` in a fresh process with the user's own
    environment (its session files go to ``temp_dir``)."""
    env = {k: v for k, v in os.environ.items() if k not in ("RAY_TMPDIR", "RAY_ADDRESS")}
    if ORIGINAL_RAY_TMPDIR is not None:
        env["RAY_TMPDIR"] = ORIGINAL_RAY_TMPDIR
    code = ("import ray; ray.init(num_cpus=1, include_dashboard=False, _temp_dir="
            f"{str(temp_dir)!r}); print('ok'); ray.shutdown()")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120)


ORIGINAL_RAY_TMPDIR = os.environ.get("RAY_TMPDIR")


@pytest.fixture(scope="session", autouse=True)
def ray_leaves_nothing_behind(tmp_path_factory):
    """Every Ray the suite starts keeps its files in a pytest folder (RAY_TMPDIR), and at
    the end the machine's address file is as it was and none of those Rays is alive."""
    before = _address_file_state()
    ray_tmp = short_temp_dir()
    os.environ["RAY_TMPDIR"] = str(ray_tmp)
    yield ray_tmp
    import ray

    if ray.is_initialized():
        ray.shutdown()
    if ORIGINAL_RAY_TMPDIR is None:
        os.environ.pop("RAY_TMPDIR", None)
    else:
        os.environ["RAY_TMPDIR"] = ORIGINAL_RAY_TMPDIR
    deadline = time.time() + 90  # Ray's agents may take a minute to exit (seen with Ray 2.6x)
    while ray_processes(str(ray_tmp)) and time.time() < deadline:
        time.sleep(1.0)
    left = ray_processes(str(ray_tmp))
    for pid in left:
        try:
            os.kill(pid, 9)
        except OSError:
            pass
    assert _address_file_state() == before, f"the suite changed {GLOBAL_ADDRESS_FILE}"
    assert not left, f"the suite left Ray processes running: {left}"
    plain = short_temp_dir()
    done = plain_ray_init_works(plain)
    shutil.rmtree(plain, ignore_errors=True)
    shutil.rmtree(ray_tmp, ignore_errors=True)
    assert done.returncode == 0 and "ok" in done.stdout, done.stderr[-2000:]


@pytest.fixture(scope="session")
def plan():
    """A 15 s nominal plan at the physics rate."""
    return plan_gait(GaitConfig(), 15.0, PhysicsConfig().dt_s)


@pytest.fixture
def standing_robot(plan):
    """A robot standing in the gait's initial pose on the clean floor, settled for 1 s."""
    robot = BipedRobot()
    episode = sample_episode(NO_DISTURBANCES, np.random.default_rng(0), 10.0)
    robot.load(episode, plan.trunk_m[0] + np.array([0, 0, 0.0005]), plan.joints_rad[0],
               np.random.default_rng(1))
    robot.step(240)
    yield robot
    robot.close()


SLOW_FIXTURES = {"two_worker_run", "robust_generation", "finished_run", "shared_ray"}
"""Fixtures that train a run or start Ray: a test using one is ``slow`` and ``ray``. A test
that trains, starts Ray or spawns a process itself carries ``@pytest.mark.slow`` (or its
module's ``pytestmark``); ``pytest -m "not slow"`` is the fast subset, CI runs everything."""


def pytest_collection_modifyitems(config, items):
    """Mark the tests that use a fixture of ``SLOW_FIXTURES`` as slow and ray."""
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)
            item.add_marker(pytest.mark.ray)


def free_port() -> int:
    """A free TCP port on loopback."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


from contextlib import contextmanager  # noqa: E402


@contextmanager
def ray_head(port: int, temp_dir: Path, *extra: str):
    """A ``ray start --head --block`` on loopback in a child process, stopped on exit.

    --block keeps the head in this child: stopping the child stops that head alone (``ray
    stop`` would stop every Ray on the machine). The head keeps its files (and its address
    file) in ``temp_dir``, never in the machine's default Ray folder."""
    import signal

    ray_bin = str(Path(sys.executable).parent / "ray")
    head = subprocess.Popen([ray_bin, "start", "--head", "--block", "--node-ip-address=127.0.0.1",
                             f"--port={port}", "--num-cpus=2", f"--temp-dir={temp_dir}",
                             "--disable-usage-stats", *extra],
                            env={**os.environ, "RAY_ADDRESS": ""}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        yield head
    finally:
        head.send_signal(signal.SIGTERM)
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)


@pytest.fixture(scope="module")
def shared_ray():
    """One local Ray (2 CPUs) for a module's runs, started as a run starts its own. A
    WorkerPool uses the Ray already running in its process and leaves it running (its
    actors are still its own), so each run of the module skips a Ray start (5-8 s here);
    the Ray stops at the module's end. Tests of how a run starts, joins or leaves Ray do not
    take it (tests/test_pool.py, test_cluster.py, test_global_state.py)."""
    import ray

    from biped_marl.workers.pool.ray_pool import _start_local_ray

    if ray.is_initialized():
        raise RuntimeError("shared_ray: a Ray is already running in the test process")
    _start_local_ray(2)
    yield
    ray.shutdown()


@pytest.fixture
def experiment():
    """Loads an ``experiments/<name>.py`` script as a module (the scripts are not installed)."""
    import importlib.util

    def load(name: str):
        path = Path(__file__).resolve().parents[1] / "experiments" / f"{name}.py"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load
