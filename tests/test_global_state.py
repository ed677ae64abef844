"""The suite and the CLIs leave no Ray behind: a user's plain ``ray.init()`` still works."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import GLOBAL_ADDRESS_FILE, plain_ray_init_works, ray_processes, short_temp_dir

TRAIN = "from biped_marl.workers.cli import train_cli; train_cli()"


def _gafrl_train(args: list[str], env: dict, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", TRAIN, *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


@pytest.mark.slow
def test_gafrl_train_leaves_no_ray_after_ctrl_c_or_a_bad_config(tmp_path):
    ray_tmp = short_temp_dir()
    try:
        _interrupt_and_refuse(tmp_path, ray_tmp)
    finally:
        shutil.rmtree(ray_tmp, ignore_errors=True)


def _interrupt_and_refuse(tmp_path: Path, ray_tmp: Path) -> None:
    env = {**os.environ, "RAY_TMPDIR": str(ray_tmp)}
    before = GLOBAL_ADDRESS_FILE.read_bytes() if GLOBAL_ADDRESS_FILE.exists() else None
    run = _gafrl_train(["--agent", "gafrl-a", "--out", str(tmp_path / "run"), "--population",
                        "4", "--scenarios", "1", "--window-s", "0.5", "--quiet",
                        "--max-walk-time-s", "2", "--validation-seeds", "1",
                        "--max-generations", "500", "--keep-going"], env)
    deadline = time.time() + 120
    while not (tmp_path / "run" / "generations.csv").exists():  # Ray is up, training runs
        assert run.poll() is None and time.time() < deadline, run.stderr.read()
        time.sleep(0.5)
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 130, err
    assert "Traceback" not in err and "--resume" in err
    bad = _gafrl_train(["--control-hz", "70", "--out", str(tmp_path / "bad")], env)
    _, err = bad.communicate(timeout=120)
    assert bad.returncode == 2 and "control_hz" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()
    deadline = time.time() + 90
    while ray_processes(str(ray_tmp)) and time.time() < deadline:
        time.sleep(1.0)
    assert ray_processes(str(ray_tmp)) == []
    after = GLOBAL_ADDRESS_FILE.read_bytes() if GLOBAL_ADDRESS_FILE.exists() else None
    assert after == before
    done = plain_ray_init_works(ray_tmp / "plain")
    assert done.returncode == 0 and "ok" in done.stdout, done.stderr[-2000:]
