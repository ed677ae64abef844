"""Beyond one machine: a run on a multi-node Ray cluster gives the local run's bytes, and
losing a whole worker node mid-run changes nothing (``ray.cluster_utils.Cluster``: a head
with no CPU and two 1-CPU worker nodes on this machine)."""

import os
import threading
import time
from pathlib import Path

import pytest

from biped_marl.workers.cli import train_main

RUN = ["--agent", "gafrl-b", "--seed", "3", "--population", "4", "--scenarios", "2",
       "--window-s", "1.0", "--validation-seeds", "2", "--max-walk-time-s", "6",
       "--held-out-seeds", "1", "--max-generations", "3", "--keep-going", "--workers", "2",
       "--quiet"]
"""A short robust run that keeps both workers busy for a few seconds per generation."""

pytestmark = [pytest.mark.slow, pytest.mark.ray]


@pytest.fixture
def cluster():
    from ray.cluster_utils import Cluster

    temp_dir = str(Path(os.environ["RAY_TMPDIR"]) / "cluster")
    c = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 0, "temp_dir": temp_dir, "include_dashboard": False})
    nodes = [c.add_node(num_cpus=1) for _ in range(2)]
    c.wait_for_nodes()
    yield c, nodes
    c.shutdown()


def _generations(folder: Path) -> bytes:
    return (folder / "generations.csv").read_bytes()


def test_a_multi_node_run_and_a_lost_node_give_the_local_bytes(cluster, tmp_path):
    c, nodes = cluster
    local = tmp_path / "local"
    train_main([*RUN, "--out", str(local)])
    joined = tmp_path / "joined"
    train_main([*RUN, "--address", c.address, "--out", str(joined)])
    assert _generations(joined) == _generations(local)

    def lose_a_node():  # mid-run: a worker node goes away at once, a fresh one joins
        time.sleep(6.0)
        c.remove_node(nodes[1], allow_graceful=False)
        c.add_node(num_cpus=1)

    killer = threading.Thread(target=lose_a_node)
    killer.start()
    lost = tmp_path / "lost"
    try:
        train_main([*RUN, "--address", c.address, "--out", str(lost)])
    finally:
        killer.join()
    assert _generations(lost) == _generations(local)
