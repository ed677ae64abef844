"""A committed run regenerates byte for byte from the command its config.json records."""

import json
import shlex
from pathlib import Path

import pytest

from biped_marl.workers.cli import train_main

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_the_committed_tiny_run_regenerates_byte_for_byte(tmp_path):
    committed = ROOT / "tests" / "fixtures" / "tiny-robust"
    record = json.loads((committed / "config.json").read_text())
    argv = shlex.split(record["command"])
    assert argv[0] == "gafrl-train"
    out = argv.index("--out")
    argv[out + 1] = str(tmp_path / "again")
    train_main([*argv[1:], "--quiet", "--workers", "2"])
    for name in ("generations.csv", "held_out.csv", "summary.json"):
        assert (tmp_path / "again" / name).read_bytes() == (committed / name).read_bytes(), \
            f"{name} differs: regenerate tests/fixtures/tiny-robust with the command in its config.json (--out tests/fixtures/tiny-robust)"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["linear", "expert"])
def test_the_committed_reference_walks_are_what_the_code_walks(name):
    """The reference cache keys its walks by the sources that shape them
    (``artifacts.WALK_SOURCES``); whatever the key, a committed walk must be what the
    current code walks on its seed."""
    import pandas as pd

    from biped_marl.workers.evaluation.held_out import evaluate_policy, reference_policy
    from biped_marl.workers.pool.ray_pool import InProcessPool
    from biped_marl.workers.reporting.balance_targets import cached_walks
    from biped_marl.workers.training.run_folder import load_run

    run = ROOT / "results" / "paper" / "robust" / "gafrl-a-seed0"
    config, _ = load_run(run)
    cached = cached_walks(ROOT / config.reference_cache, name, config.seed, 50)
    assert cached is not None
    seeds = list(cached.index[:2])
    env = config.env_config_dict()
    with InProcessPool(env) as pool:
        rows = evaluate_policy(pool, reference_policy(name, env), config.seed, 2,
                               config.max_walk_time_s, seeds=seeds)
    walked = pd.DataFrame([{k: v for k, v in r.items() if k != "trace"} for r in rows])
    expected = cached.loc[seeds].reset_index()
    for column in ("walk_time_s", "success", "zmp_rms_x_m", "chatter_y_share", "steps"):
        assert list(walked[column]) == pytest.approx(list(expected[column]), rel=1e-9), column
