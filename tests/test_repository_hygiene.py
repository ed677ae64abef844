"""The project speaks of the project: no work-session words and no machine's absolute paths in
any tracked text file (code, docs, results, configs), and the committed results stay small."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SESSION_WORDS = re.compile(
    r"(?i)\bsessions?[ -]\d+|\b(?:this|that|previous|next|earlier|later|last|one|each) "
    r"(?:work )?session\b|\bwork sessions?\b")
"""Words of work sessions ("session 7", "this session"); pytest's and Ray's technical
``session`` (a fixture scope, Ray's session files) do not match."""
SYSTEM_ROOTS = ("usr", "etc", "dev", "proc", "sys", "bin", "lib", "opt")
"""Standard system locations a file may name."""
ABSOLUTE_PATH = re.compile(
    r"(?<![\w.\-~:/\\}])/(?!(?:%s)/)[A-Za-z_][\w.-]*/[\w.-]+" % "|".join(SYSTEM_ROOTS))
"""A path from the filesystem root (two components at least) outside the system locations;
URLs (``://``) and relative paths do not match."""
RESULTS_LIMIT_BYTES = 10 * 1024 * 1024
"""The curated results/ stays within 10 MB."""


def tracked_text_files() -> list[Path]:
    """Every tracked file that decodes as UTF-8 text, this file excepted."""
    try:
        names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                               check=True).stdout.decode().split("\0")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: nothing is tracked")
    files = []
    for name in filter(None, names):
        path = ROOT / name
        if path.resolve() == Path(__file__).resolve() or not path.is_file():
            continue
        try:
            files.append((path, path.read_text(encoding="utf-8")))
        except UnicodeDecodeError:
            continue  # binary: npz, png
    return files


def test_no_work_session_words_in_tracked_files():
    found = [f"{p.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
             for p, text in tracked_text_files() for m in SESSION_WORDS.finditer(text)]
    assert not found, "work-session words: date things and cite commits instead\n" + \
        "\n".join(found[:20])


def test_no_absolute_paths_of_a_machine_in_tracked_files():
    checkout_parent = str(ROOT.parent)
    found = []
    for path, text in tracked_text_files():
        for m in ABSOLUTE_PATH.finditer(text):
            found.append(f"{path.relative_to(ROOT)}: {m.group(0)!r}")
        if checkout_parent != "/" and checkout_parent + "/" in text:
            found.append(f"{path.relative_to(ROOT)}: the checkout's parent folder")
    assert not found, "absolute paths: record them relative to the run folder or the " \
        "repository\n" + "\n".join(found[:20])


def test_the_patterns_catch_what_they_are_for():
    assert SESSION_WORDS.search("trained in session 6 from a snapshot")
    assert SESSION_WORDS.search("measured this session")
    assert not SESSION_WORDS.search('@pytest.fixture(scope="session")')
    assert ABSOLUTE_PATH.search("copied from /work/trials/runs into results")
    assert ABSOLUTE_PATH.search("--out /tmp/pfx/c0")
    assert not ABSOLUTE_PATH.search("see https://example.org/a/b and results/paper/robust")
    assert not ABSOLUTE_PATH.search("/usr/bin/env bash, 40 m/s, 1 / |r|")
    assert not ABSOLUTE_PATH.search("f\"{base}/api/version\"")  # an f-string continuation


def tracked_results() -> list[Path]:
    """The committed record: every file under results/ that git tracks. What a user's run
    writes there (``results/quick/``, ``results/run/``: git ignores them) is not part of it."""
    try:
        names = subprocess.run(["git", "ls-files", "-z", "results"], cwd=ROOT,
                               capture_output=True, check=True).stdout.decode().split("\0")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: nothing is tracked")
    return [ROOT / name for name in filter(None, names) if (ROOT / name).is_file()]


def test_results_stay_curated():
    size = sum(p.stat().st_size for p in tracked_results())
    assert size <= RESULTS_LIMIT_BYTES, \
        f"results/ tracks {size / 2**20:.1f} MB (at most {RESULTS_LIMIT_BYTES / 2**20:g})"
    pickles = [p for p in (ROOT / "results").rglob("*.pkl")]
    assert not pickles, f"a run folder never holds a pickle: {pickles[:3]}"


def test_a_users_run_outside_the_record_does_not_count(tmp_path):
    """The main job writes results/quick/, which git ignores: the curated size is what git
    tracks, so a user's run cannot push the suite red."""
    ignored = subprocess.run(["git", "check-ignore", "-q", "results/quick/summary.json"],
                             cwd=ROOT)
    if ignored.returncode == 128:
        pytest.skip("not a git checkout")
    assert ignored.returncode == 0, "results/quick/ must be ignored by git"
    assert all("results/quick/" not in str(p.relative_to(ROOT)) for p in tracked_results())
