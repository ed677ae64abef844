"""Kills at random moments lose nothing: the chaos benchmark with a few kills of each kind, and
(fast) the folder a kill before the first checkpoint leaves, which --resume starts again."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

from biped_marl.workers.evaluation import artifacts
from biped_marl.workers.training.config import TrainConfig
from biped_marl.workers.training.run_folder import RunFolder, RunFolderError

ROOT = Path(__file__).resolve().parent.parent


def _chaos():
    spec = importlib.util.spec_from_file_location("chaos", ROOT / "benchmarks" / "chaos.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["chaos"] = module  # a dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


def test_a_folder_killed_before_its_first_checkpoint_resumes_from_the_start(tmp_path):
    config = TrainConfig(agent_type="gafrl-a", seed=9, out=str(tmp_path / "run"))
    folder = tmp_path / "run"
    folder.mkdir()
    artifacts.write_config(folder, config.to_dict(), [], config.command())
    (folder / "export_initial.npz").write_bytes(b"written before the first checkpoint")
    assert RunFolder(folder).open(config.result_affecting(), resume=True,
                                  overwrite=False) is None
    assert not (folder / "config.json").exists()  # cleared: the run starts from the start
    other = TrainConfig(agent_type="gafrl-a", seed=10, out=str(folder))
    artifacts.write_config(folder, config.to_dict(), [], config.command())
    with pytest.raises(RunFolderError, match=r"config.json is of another config.*seed"):
        RunFolder(folder).open(other.result_affecting(), resume=True, overwrite=False)
    assert json.loads((folder / "config.json").read_text())["config"]["seed"] == 9
    # killed while Ray started, before config.json: only the run's .lock is left
    early = tmp_path / "early"
    early.mkdir()
    (early / ".lock").write_text("host h pid 1\n")
    assert RunFolder(early).open(config.result_affecting(), resume=True,
                                 overwrite=False) is None
    empty = tmp_path / "empty"  # but a folder no run has used is a mistyped --out
    empty.mkdir()
    with pytest.raises(RunFolderError, match="holds no checkpoint.json"):
        RunFolder(empty).open(config.result_affecting(), resume=True, overwrite=False)


@pytest.mark.slow
def test_the_chaos_benchmark_with_a_kill_of_each_kind_is_byte_identical(tmp_path):
    chaos = _chaos()
    config = chaos.ChaosConfig(seed=1, driver_kills=2, worker_kills=1, node_kills=1,
                               run_options=("--max-generations", "3"))
    result = chaos.run_chaos(config, tmp_path)
    kinds = [k["kind"] for k in result["kills"]]
    assert kinds.count("driver") == 2 and kinds.count("worker") == 1
    assert kinds.count("node") == 1
    assert result["identical"], result["wrong"]
    assert "byte-identical" in chaos.report(result, config)
