"""One import root, and an env that ships without the learners."""

import subprocess
import sys


def _run(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


def test_only_biped_marl_is_installed_at_the_top_level(tmp_path):
    code = ("import importlib.util as u; "
            "print([u.find_spec(n) is None for n in ('agents', 'workers')]); "
            "import biped_marl.agents.asn, biped_marl.workers.cli, biped_marl.urdf; print('ok')")
    done = _run(code, tmp_path)  # outside the checkout: the installed package alone
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["[True,", "True]", "ok"]


def test_the_env_module_loads_no_learner_and_no_worker(tmp_path):
    code = ("import sys; from biped_marl import biped_walk_v1; "
            "env = biped_walk_v1.parallel_env(max_walk_time_s=0.5, feedback='fuzzy'); "
            "env.reset(seed=0); "
            "print(sorted(m for m in sys.modules if m.startswith(('biped_marl.agents', "
            "'biped_marl.workers'))))")
    done = _run(code, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"


def test_the_package_knows_its_version():
    from importlib import metadata

    import biped_marl

    assert biped_marl.__version__ == metadata.version("biped_marl")
