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
