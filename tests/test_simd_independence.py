"""Results do not depend on the CPU's SIMD level: native dispatch against lowered dispatch.

Each check runs twice in fresh subprocesses: once with numpy and OpenBLAS at this CPU's native
level, once lowered (numpy's dispatch targets above AVX2 disabled, or above the baseline on a
CPU without AVX-512; OpenBLAS forced to an older core). The bytes must be the same.
"""

import json
import os
import subprocess
import sys

import pytest

from biped_marl.workers.pool.platform_info import lowered_dispatch_env, numpy_simd

WALK = """
import hashlib, numpy as np
from biped_marl import biped_walk_v1
from biped_marl.gait import GaitConfig, plan_gait
plan = plan_gait(GaitConfig(), 8.0, 1 / 240)
h = hashlib.sha256(plan.com_m.tobytes() + plan.trunk_m.tobytes() + plan.joints_rad.tobytes())
env = biped_walk_v1.parallel_env(max_walk_time_s=3.0, feedback="fuzzy")
obs, infos = env.reset(seed=11)
k = 0
while env.agents:
    actions = {a: np.array([-3.0 * obs[a][0] - obs[a][1]], np.float32) for a in env.agents}
    obs, rewards, terms, truncs, infos = env.step(actions)
    for a in sorted(obs):
        h.update(obs[a].tobytes() + np.float64(rewards[a]).tobytes())
        for key in sorted(infos[a]):
            h.update(np.asarray(infos[a][key], dtype=np.float64).tobytes())
    k += 1
print(h.hexdigest(), k)
"""


def _env(lowered: bool) -> dict:
    env = dict(os.environ)
    for name in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE"):
        env.pop(name, None)
    if lowered:
        env.update(lowered_dispatch_env())
    return env


def _python(code: str, lowered: bool) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_env(lowered), timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_lowering_really_changes_the_dispatch():
    code = ("import json; from biped_marl.workers.pool.platform_info import numpy_simd; "
            "print(json.dumps(numpy_simd()['active']))")
    native, lowered = json.loads(_python(code, False)), json.loads(_python(code, True))
    assert native == numpy_simd()["active"] or os.environ.get("NPY_DISABLE_CPU_FEATURES")
    assert set(lowered) < set(native) or not native


def test_seeded_walk_and_gait_plan_have_the_same_bits_at_any_simd_level():
    native, lowered = _python(WALK, False), _python(WALK, True)
    assert int(native.split()[1]) == 180  # a full 3 s walk at 60 Hz
    assert native == lowered


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["gafrl-c", "garl"])
def test_training_run_has_the_same_bytes_at_any_simd_level(tmp_path, agent):
    outputs = {}
    for lowered in (False, True):
        out = tmp_path / ("lowered" if lowered else "native")
        done = subprocess.run(
            [sys.executable, "-c", "from biped_marl.workers.cli import train_cli; train_cli()",
             "--agent", agent, "--seed", "5", "--out", str(out), "--workers", "2", "--population", "6",
             "--window-s", "1", "--max-generations", "2", "--max-walk-time-s", "2",
             "--held-out-seeds", "2", "--keep-going", "--quiet"],
            capture_output=True, text=True, env=_env(lowered), timeout=600, cwd=tmp_path)
        assert done.returncode == 0, done.stderr[-3000:]
        platform = json.loads((out / "config.json").read_text())["platform"]
        workers_active = {tuple(w["numpy_simd"]["active"]) for w in platform["workers"]}
        assert workers_active == {tuple(platform["driver"]["numpy_simd"]["active"])}, \
            "Ray workers must inherit the driver's dispatch variables"
        outputs[lowered] = [(out / name).read_bytes()
                            for name in ("generations.csv", "held_out.csv")]
    assert outputs[False] == outputs[True]


CMAES_RUN = """
import hashlib, numpy as np
from biped_marl.agents.cmaes import CMAES
es = CMAES(np.linspace(-1, 1, 17), 0.7, np.r_[np.full(10, 0.1), np.ones(7)], 20,
           np.random.default_rng(3))
h = hashlib.sha256()
for _ in range(15):
    pop = es.ask()
    h.update(pop.tobytes())
    es.tell(-np.sum(np.arange(1, 18) * (pop / 0.5) ** 2, axis=1))
print(h.hexdigest())
"""


def test_cmaes_search_is_the_same_under_lowered_dispatch():
    assert _python(CMAES_RUN, False) == _python(CMAES_RUN, True)
