"""Run folders hold one run and only its own; bad input exits 2 with one line, no traceback."""

import json
import os
import pickle
import shutil

import numpy as np
import pytest

from biped_marl.workers.cli import eval_main, train_main
from biped_marl.workers.evaluation.artifacts import atomic_write
from biped_marl.workers.training.run_folder import RunFolder, RunFolderError, from_data, to_data

TINY = ["--agent", "gafrl-a", "--seed", "1", "--population", "3", "--scenarios", "1",
        "--window-s", "0.3", "--validation-seeds", "1", "--max-walk-time-s", "1",
        "--held-out-seeds", "1", "--max-generations", "1", "--keep-going", "--quiet",
        "--workers", "1"]


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory, shared_ray):
    out = tmp_path_factory.mktemp("runs") / "done"
    train_main([*TINY, "--out", str(out)])
    return out


def _refused(argv, capsys, main=train_main) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and err
    return err.splitlines()[-1]


def test_a_fresh_run_never_takes_over_a_finished_one(finished_run, tmp_path, capsys):
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    before = (out / "generations.csv").read_bytes()
    line = _refused([*TINY, "--seed", "2", "--out", str(out)], capsys)
    assert "already holds a run" in line
    assert (out / "generations.csv").read_bytes() == before  # nothing written
    # --overwrite removes the old run before anything else: interrupted at once, nothing
    # of the old run is left for a --resume to pick up
    folder = RunFolder(out)
    folder.open({"seed": 2}, resume=False, overwrite=True)
    folder.close()
    assert not (out / "checkpoint.json").exists() and not (out / "generations.csv").exists()
    assert "holds no checkpoint.json" in _refused([*TINY, "--seed", "2", "--out", str(out),
                                                   "--resume"], capsys)


def test_a_run_killed_before_its_first_checkpoint_resumes_from_the_start(finished_run,
                                                                       tmp_path, capsys):
    """What a run writes before its first checkpoint (config.json, export_initial.npz) is
    all a --resume finds: it starts again and gives the uninterrupted run's bytes; another
    config's early files, or a finished run without its checkpoint, are refused in one line
    that names the file, and nothing in the folder is touched."""
    early = tmp_path / "early"
    early.mkdir()
    for name in ("config.json", "export_initial.npz"):
        shutil.copy(finished_run / name, early / name)
    refused = _refused([*TINY, "--seed", "3", "--out", str(early), "--resume"], capsys)
    assert "config.json" in refused and "seed" in refused
    assert sorted(p.name for p in early.iterdir()) == ["config.json", "export_initial.npz"]
    train_main([*TINY, "--out", str(early), "--resume"])
    for name in ("generations.csv", "held_out.csv", "summary.json", "policy.json"):
        assert (early / name).read_bytes() == (finished_run / name).read_bytes()
    done = tmp_path / "done"
    shutil.copytree(finished_run, done)
    (done / "checkpoint.json").unlink()
    before = {p.name: p.read_bytes() for p in done.iterdir()}
    assert "holds a finished run" in _refused([*TINY, "--out", str(done), "--resume"], capsys)
    assert {p.name: p.read_bytes() for p in done.iterdir()} == before


def test_a_config_file_edited_by_hand_is_named_and_nothing_is_touched(finished_run, tmp_path,
                                                                     capsys):
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    config = json.loads((out / "config.json").read_text())
    config["config"]["seed"] = 99  # an edit of config.json fools neither way of resuming
    (out / "config.json").write_text(json.dumps(config))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "seed" in _refused([*TINY, "--seed", "99", "--out", str(out), "--resume"], capsys)
    line = _refused([*TINY, "--out", str(out), "--resume", "--max-generations", "2"], capsys)
    assert "config.json differs from" in line and "['seed']" in line and "restore it" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    shutil.copy(finished_run / "config.json", out / "config.json")  # restored: it resumes
    train_main([*TINY, "--out", str(out), "--resume", "--max-generations", "2"])
    assert (out / "generations.csv").read_text().count("\n") == 3


def test_a_missing_export_is_written_again_on_resume(finished_run, tmp_path, capsys):
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    (out / "export_initial.npz").unlink()
    train_main([*TINY, "--out", str(out), "--resume", "--max-generations", "2"])
    assert "export_initial.npz was missing; written again from the run seed" in \
        capsys.readouterr().err
    with np.load(out / "export_initial.npz") as again, \
            np.load(finished_run / "export_initial.npz") as first:
        assert sorted(again.files) == sorted(first.files)
        assert all(np.array_equal(again[k], first[k]) for k in first.files)


def test_a_crafted_pickle_is_never_loaded(tmp_path, capsys):
    out = tmp_path / "evil"
    out.mkdir()
    marker = tmp_path / "ran"

    class Exploit:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    (out / "checkpoint.pkl").write_bytes(pickle.dumps(Exploit()))
    line = _refused([*TINY, "--out", str(out), "--resume"], capsys)
    assert "never loaded" in line and not marker.exists()


@pytest.mark.parametrize("content", [b"", b'{"config": {}, "sta', b"\x80\x04\x95binary"])
def test_a_corrupt_checkpoint_is_refused(finished_run, tmp_path, capsys, content):
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    (out / "checkpoint.json").write_bytes(content)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    line = _refused([*TINY, "--out", str(out), "--resume"], capsys)
    assert "corrupt" in line and "checkpoint.json" in line and "--overwrite" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing touched


def test_a_second_run_on_a_locked_folder_is_refused_and_told_the_owner(tmp_path, capsys):
    out = tmp_path / "busy"
    owner = RunFolder(out)
    owner.open({}, resume=False, overwrite=False)
    try:
        line = _refused([*TINY, "--out", str(out)], capsys)
        assert "in use by" in line and f"pid {os.getpid()}" in line
    finally:
        owner.close()


def test_resume_of_an_empty_or_mistyped_folder_is_refused_and_leaves_nothing(tmp_path,
                                                                               capsys):
    typo = tmp_path / "typo" / "run"
    assert "holds no" in _refused([*TINY, "--out", str(typo), "--resume"], capsys)
    assert list(tmp_path.iterdir()) == []  # neither folder nor lock file stays behind
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "holds no" in _refused([*TINY, "--out", str(empty), "--resume"], capsys)
    assert empty.is_dir() and list(empty.iterdir()) == []  # the user's folder stays


def test_a_finished_or_refused_run_leaves_no_lock_file(finished_run, tmp_path, capsys):
    assert not (finished_run / ".lock").exists()
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    assert "already holds a run" in _refused([*TINY, "--out", str(out)], capsys)
    assert not (out / ".lock").exists()


def test_a_lock_taken_as_the_owner_lets_go_is_retaken_on_the_live_file(tmp_path,
                                                                      monkeypatch):
    """B opens .lock just before the owner removes it and lets go: B's flock then holds a
    removed file, and B must lock the one at the path, or a third run could take the
    folder beside B."""
    import biped_marl.workers.training.run_folder as run_folder

    out = tmp_path / "R"
    owner = RunFolder(out)
    owner.open({}, resume=False, overwrite=False)
    real_open, opened = open, []

    def open_then_owner_lets_go(path, *args, **kwargs):
        handle = real_open(path, *args, **kwargs)
        if not opened:
            opened.append(path)
            owner.close()
        return handle

    monkeypatch.setattr(run_folder, "open", open_then_owner_lets_go, raising=False)
    second = RunFolder(out)
    second.open({}, resume=False, overwrite=False)
    monkeypatch.undo()
    try:
        assert opened and (out / ".lock").exists()
        with pytest.raises(RunFolderError, match="in use by"):
            RunFolder(out).open({}, resume=False, overwrite=False)
    finally:
        second.close()
    assert not (out / ".lock").exists()


@pytest.mark.parametrize("extra, match", [
    (["--control-hz", "70"], "control_hz"),
    (["--held-out-seeds", "0"], "held_out_seeds"),
    (["--max-walk-time-s", "1e9"], "max_walk_time_s"),
    (["--protocol", "paper", "--agent", "frl-a", "--scenarios", "0"], "scenarios"),
])
def test_bad_configs_exit_2_with_one_line(tmp_path, capsys, extra, match):
    out = tmp_path / "never"
    assert match in _refused([*TINY, "--out", str(out), *extra], capsys)
    assert not out.exists()


def test_out_naming_a_file_or_under_a_file_is_refused(tmp_path, capsys):
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    assert "names a file" in _refused([*TINY, "--out", str(afile)], capsys)
    assert "under the file" in _refused([*TINY, "--out", str(afile / "sub")], capsys)


@pytest.mark.parametrize("edit, match", [
    (lambda p: "", "not a valid policy"),
    (lambda p: json.dumps(p)[:40], "not a valid policy"),
    (lambda p: "\x00\x01\x02binary", "not a valid policy"),
    (lambda p: json.dumps({k: v for k, v in p.items() if k != "critics"}), "critics"),
    (lambda p: json.dumps({**p, "agents": {a: {"genome": g["genome"][:5]}
                                          for a, g in p["agents"].items()}}), "shape"),
    (lambda p: json.dumps({**p, "agents": {a: {"genome": [float("nan")] * 17}
                                          for a in p["agents"]}}), "finite"),
    (lambda p: json.dumps({**p, "agents": {a: {"genome": ["x"] * 17}
                                          for a in p["agents"]}}), "numbers"),
])
def test_gafrl_eval_refuses_a_bad_policy_file(finished_run, tmp_path, capsys, edit, match):
    folder = tmp_path / "p"
    folder.mkdir()
    policy = json.loads((finished_run / "policy.json").read_text())
    (folder / "policy.json").write_text(edit(policy))
    line = _refused(["--policy", str(folder), "--seeds", "1", "--out", str(tmp_path / "o")],
                    capsys, main=eval_main)
    assert match in line
    assert not (tmp_path / "o").exists()


def test_checkpoint_data_round_trips_exactly_and_atomic_writes_leave_no_temporaries(tmp_path):
    rng = np.random.default_rng(3)
    state = {"population": rng.normal(size=(4, 17)), "rng": rng.bit_generator.state,
             "rows": [{"x": np.float64(0.1) + 1e-17, "ok": np.bool_(True), "n": np.int64(3)}],
             "nothing": None, "nan": float("nan")}
    back = from_data(json.loads(json.dumps(to_data(state))))
    assert np.array_equal(back["population"], state["population"])
    assert back["population"].dtype == np.float64
    assert back["rng"] == state["rng"]
    assert back["rows"][0] == {"x": 0.10000000000000002, "ok": True, "n": 3}  # exact bits
    target = tmp_path / "f.txt"
    atomic_write(target, "one")
    atomic_write(target, "two")
    assert target.read_text() == "two" and os.listdir(tmp_path) == ["f.txt"]
    with pytest.raises(ValueError, match="non-numeric"):
        from_data({"__ndarray__": [1], "dtype": "|O", "shape": [1]})
    with pytest.raises(RunFolderError):
        RunFolder.check_path(target)


def test_gafrl_eval_never_writes_into_the_folder_it_reads(finished_run, tmp_path,
                                                          monkeypatch):
    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    before = sorted(p.name for p in run.iterdir())
    monkeypatch.chdir(tmp_path)
    eval_main(["--policy", str(run), "--seeds", "1", "--max-walk-time-s", "1"])
    assert sorted(p.name for p in run.iterdir()) == before
    assert (tmp_path / "results" / "eval" / "run" / "eval.csv").exists()


def test_resume_refuses_a_checkpoint_with_an_unknown_field(finished_run, tmp_path, capsys):
    out = tmp_path / "R"
    shutil.copytree(finished_run, out)
    payload = json.loads((out / "checkpoint.json").read_text())
    payload["config"]["other_unknown_field"] = 1.0
    (out / "checkpoint.json").write_text(json.dumps(payload))
    assert "other_unknown_field" in _refused([*TINY, "--out", str(out), "--resume",
                                              "--max-generations", "3"], capsys)


def test_a_folder_written_under_a_renamed_field_still_loads_and_resumes(finished_run,
                                                                       tmp_path):
    """config.json and checkpoints written when ``agent_type`` was called ``agent`` read
    under the current name (``config.RENAMED_FIELDS``)."""
    from biped_marl.workers.training.run_folder import load_run

    out = tmp_path / "old"
    shutil.copytree(finished_run, out)
    for name in ("config.json", "checkpoint.json"):
        payload = json.loads((out / name).read_text())
        payload["config"]["agent"] = payload["config"].pop("agent_type")
        (out / name).write_text(json.dumps(payload))
    config, state = load_run(out, need_state=True)
    assert config.agent_type == "gafrl-a" and state["generation"] == 1
    summary = train_main([*TINY, "--out", str(out), "--resume", "--max-generations", "2"])
    assert summary["iterations"] == 2
