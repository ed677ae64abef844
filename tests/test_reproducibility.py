"""Fixed-seed determinism of the env, in one process and across processes."""

import hashlib
import subprocess
import sys

import numpy as np

from biped_marl import biped_walk_v1

SCRIPT = """
import hashlib, numpy as np
from biped_marl import biped_walk_v1
env = biped_walk_v1.parallel_env(max_walk_time_s=4.0, feedback="fuzzy")
obs, infos = env.reset(seed=11)
h = hashlib.sha256()
k = 0
while env.agents:
    actions = {a: np.array([np.sin(0.05 * k) * 4.0], np.float32) for a in env.agents}
    obs, rewards, terms, truncs, infos = env.step(actions)
    for a in sorted(obs):
        h.update(obs[a].tobytes())
        h.update(np.float64(rewards[a]).tobytes())
        for key in sorted(infos[a]):
            h.update(np.asarray(infos[a][key], dtype=np.float64).tobytes())
    k += 1
print(h.hexdigest(), k)
"""


def _trajectory_hash() -> str:
    return subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_trajectory_hash_is_identical_across_processes():
    first, second = _trajectory_hash(), _trajectory_hash()
    assert first == second
    assert int(first.split()[1]) > 10  # a real trajectory, not an instant fall


def test_reset_with_same_seed_repeats_and_other_seed_differs():
    env = biped_walk_v1.parallel_env(max_walk_time_s=3.0)

    def run(seed):
        env.reset(seed=seed)
        h = hashlib.sha256()
        while env.agents:
            obs, rewards, *_ = env.step({a: np.array([2.0], np.float32) for a in env.agents})
            h.update(obs["agent_x"].tobytes() + obs["agent_y"].tobytes())
        return h.hexdigest()

    a, b, c = run(5), run(5), run(6)
    env.close()
    assert a == b
    assert a != c
