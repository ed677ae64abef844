"""Beyond one machine: a run on a multi-node Ray cluster (``ray.cluster_utils.Cluster``: a
head with no CPU and two 1-CPU worker nodes on this machine) and a run submitted as a Ray
Job give the local run's bytes, and losing a whole worker node mid-run changes nothing."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from biped_marl.workers.cli import train_main
from conftest import free_port, ray_head

RUN = ["--agent", "gafrl-b", "--seed", "3", "--population", "4", "--scenarios", "2",
       "--window-s", "1.0", "--validation-seeds", "2", "--max-walk-time-s", "6",
       "--held-out-seeds", "1", "--max-generations", "3", "--keep-going", "--workers", "2",
       "--quiet"]
"""A short robust run that keeps both workers busy for a few seconds per generation (the
robust default, whose walks from Table 3 fall early)."""

pytestmark = [pytest.mark.slow, pytest.mark.ray]


@pytest.fixture
def cluster():
    from ray.cluster_utils import Cluster

    # the nodes keep their files under the suite's RAY_TMPDIR (Ray's default follows it)
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0,
                                                      "include_dashboard": False})
    try:
        nodes = [c.add_node(num_cpus=1) for _ in range(2)]
        c.wait_for_nodes()
        yield c, nodes
    finally:
        c.shutdown()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory) -> Path:
    """The short run on a local 2-worker Ray: the bytes every other way must give."""
    out = tmp_path_factory.mktemp("local") / "run"
    train_main([*RUN, "--out", str(out)])
    return out


def _generations(folder: Path) -> bytes:
    return (folder / "generations.csv").read_bytes()


def _wait_for_rows(folder: Path, rows: int, process, timeout_s: float = 300.0) -> None:
    """Wait until the run in ``folder`` has written ``rows`` generations (bounded)."""
    deadline = time.time() + timeout_s
    path = folder / "generations.csv"
    while time.time() < deadline:
        if path.exists() and len(path.read_text().splitlines()) > rows:
            return
        if process.poll() is not None:
            raise AssertionError(f"the run ended (exit {process.returncode}) before "
                                 f"generation {rows}")
        time.sleep(0.2)
    raise AssertionError(f"no generation {rows} in {timeout_s:.0f} s")


def test_a_multi_node_run_and_a_lost_node_give_the_local_bytes(cluster, local_run, tmp_path):
    c, nodes = cluster
    local = local_run
    joined = tmp_path / "joined"
    train_main([*RUN, "--address", c.address, "--out", str(joined)])
    assert _generations(joined) == _generations(local)

    # the same run in its own process; once its first generation is written, a worker
    # node goes away at once (no graceful exit) and a fresh 1-CPU node joins
    lost = tmp_path / "lost"
    train = str(Path(sys.executable).parent / "gafrl-train")
    loud = [a for a in RUN if a != "--quiet"]  # with the progress line
    process = subprocess.Popen([train, *loud, "--address", c.address, "--out", str(lost)],
                               env={**os.environ, "RAY_ADDRESS": ""},
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_rows(lost, 1, process)
        assert process.poll() is None  # mid-run
        c.remove_node(nodes[1], allow_graceful=False)
        c.add_node(num_cpus=1)
        _, stderr = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, stderr[-2000:]
    assert _generations(lost) == _generations(local)
    # the progress line counts the workers alive and says that a node left
    assert "workers 2/2 alive" in stderr
    assert "left the cluster" in stderr, stderr[-2000:]


AGENT_WAIT_S = 120.0
"""How long a job submission is retried while the head's job agent is not yet up (s)."""


def _wait_for_http(url: str, head, timeout_s: float = 120.0) -> None:
    """Wait until ``url`` answers (the head's job server), bounded."""
    import urllib.error
    import urllib.request

    deadline = time.time() + timeout_s
    while True:
        try:
            urllib.request.urlopen(url, timeout=2).close()
            return
        except urllib.error.HTTPError:  # it answers (it may ask the CLI for its token)
            return
        except OSError:
            if time.time() > deadline or head.poll() is not None:
                raise AssertionError(f"the head's job server at {url} did not come up")
            time.sleep(0.5)


def test_a_ray_job_writes_the_run_folder_with_the_local_bytes(local_run, tmp_path):
    """``ray job submit -- gafrl-train …`` against a ``ray start --head``: the job joins the
    head's cluster (RAY_ADDRESS, set by Ray for the job) and writes the run folder."""
    local = local_run
    ray_bin = str(Path(sys.executable).parent / "ray")
    port, dashboard, agent = free_port(), free_port(), free_port()
    temp_dir = Path(os.environ["RAY_TMPDIR"]) / "job-head"
    # the job agent's own port too: Ray's default (52365) is taken by any other Ray on the
    # machine (a training's local Ray), and then the job server finds no agent
    with ray_head(port, temp_dir, "--include-dashboard=true", f"--dashboard-port={dashboard}",
                  f"--dashboard-agent-listen-port={agent}") as head:
        _wait_for_http(f"http://127.0.0.1:{dashboard}/api/version", head)
        deadline, attempt = time.time() + AGENT_WAIT_S, 0
        while True:
            attempt += 1  # each try its own folder: a dropped submit may still have started
            job = tmp_path / f"job-{attempt}"
            submitted = subprocess.run(
                [ray_bin, "job", "submit", "--address", f"http://127.0.0.1:{dashboard}", "--",
                 str(Path(sys.executable).parent / "gafrl-train"), *RUN, "--out", str(job)],
                env={**os.environ, "RAY_ADDRESS": ""}, capture_output=True, text=True,
                timeout=600)
            log = submitted.stdout + submitted.stderr
            # the job agent registers after the dashboard, and a loaded head can drop the
            # first connections: both are asked again until the deadline
            not_ready = ("No available agent to submit job" in log
                         or "Remote end closed connection without response" in log)
            if not not_ready or time.time() > deadline:
                break
            time.sleep(2.0)
    assert submitted.returncode == 0, log[-2000:]
    assert "succeeded" in log and "Connected to Ray cluster" in log, log[-2000:]
    assert _generations(job) == _generations(local)
