"""The Ray pool and the training loop: small real runs on a local Ray and on a joined cluster."""

import json
import os
import shutil
import signal
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from biped_marl.workers.cli import parse_train_args, train_main
from biped_marl.workers.evaluation.rollouts import rollout
from biped_marl.workers.pool.ray_pool import WorkerPool
from biped_marl.workers.training.trainer import Trainer

SMALL = ["--population", "6", "--window-s", "0.5", "--max-generations", "2",
         "--max-walk-time-s", "3", "--held-out-seeds", "2", "--scenarios", "2",
         "--validation-seeds", "2", "--keep-going", "--quiet"]
"""A small run of the default (robust) protocol."""


def _csv(path: Path) -> bytes:
    return (path / "generations.csv").read_bytes()


def _train(tmp: Path, name: str, *extra: str) -> Path:
    out = tmp / name
    train_main(["--agent", "gafrl-a", "--seed", "3", "--out", str(out), *SMALL, *extra])
    return out


@pytest.fixture(scope="module")
def two_worker_run(tmp_path_factory):
    return _train(tmp_path_factory.mktemp("runs"), "w2", "--workers", "2")


def test_small_run_writes_its_outputs(two_worker_run):
    out = two_worker_run
    for name in ("config.json", "generations.csv", "timings.csv", "zmp_last.csv",
                 "export_initial.npz", "export_final.npz", "policy.json", "checkpoint.json",
                 "held_out.csv", "held_out_summary.csv", "summary.json",
                 "held_out_timing.json"):
        assert (out / name).exists(), name
    import pandas as pd
    rows = pd.read_csv(out / "generations.csv")
    assert list(rows["generation"]) == [1, 2]
    assert rows["sim_seconds_total"].is_monotonic_increasing
    # 2 agents x 6 genomes x 2 scenarios, plus 2 validation walks per fresh candidate
    first = 24 + 2 * rows["candidates_walked"][0]
    assert list(rows["episodes_total"]) == [first, first + 24 + 2 * rows["candidates_walked"][1]]
    summary = pd.read_csv(out / "held_out_summary.csv")
    assert list(summary["controller"]) == ["champion", "expert", "linear"]
    assert (summary["seeds"] == 2).all()
    trace = pd.read_csv(out / "zmp_last.csv")
    assert {"zmp_x_m", "desired_x_m", "support_y_min_m"} <= set(trace.columns)


def test_one_worker_gives_identical_generations_csv(two_worker_run, tmp_path):
    one = _train(tmp_path, "w1", "--workers", "1")
    assert _csv(one) == _csv(two_worker_run)


def test_resume_matches_an_uninterrupted_run(two_worker_run, tmp_path):
    out = tmp_path / "resumed"
    base = ["--agent", "gafrl-a", "--seed", "3", "--out", str(out), "--workers", "2",
            "--population", "6", "--window-s", "0.5", "--max-walk-time-s", "3",
            "--held-out-seeds", "2", "--scenarios", "2", "--validation-seeds", "2",
            "--keep-going", "--quiet"]  # as _train's
    train_main(base + ["--max-generations", "1"])  # a run stopped after one generation
    train_main(base + ["--max-generations", "2", "--resume"])
    assert _csv(out) == _csv(two_worker_run)


def test_resume_with_a_changed_config_is_refused(two_worker_run, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(two_worker_run, out)
    config, _, _ = parse_train_args(["--agent", "gafrl-a", "--seed", "4", "--out", str(out),
                                     *SMALL])
    with WorkerPool(config.env_config_dict(), workers=1) as pool:
        with pytest.raises(ValueError, match="seed"):
            Trainer(config, pool, progress=False).run(resume=True)


def test_killing_a_worker_mid_run_gives_identical_results(two_worker_run, tmp_path):
    config, _, _ = parse_train_args(["--agent", "gafrl-a", "--seed", "3", "--workers", "2",
                                     "--out", str(tmp_path / "killed"), *SMALL])
    with WorkerPool(config.env_config_dict(), workers=2) as pool:
        victim = pool.pids()[0]

        def kill_soon():
            time.sleep(1.5)
            os.kill(victim, signal.SIGKILL)

        killer = threading.Thread(target=kill_soon)
        killer.start()
        Trainer(config, pool, progress=False).run()
        killer.join()
        assert victim not in pool.pids()  # the actor really died and was restarted
    assert _csv(tmp_path / "killed") == _csv(two_worker_run)


def test_early_faller_ranks_below_survivor():
    from biped_marl.agents.asn import expert_genome
    from biped_marl.agents.critics import FuzzyCritic
    from biped_marl.env import BipedWalkEnv
    env = BipedWalkEnv(max_walk_time_s=10.0)
    critic = FuzzyCritic.from_table4("crisp").to_dict()
    critics = {"agent_x": critic, "agent_y": critic}
    good = {a: expert_genome() * np.r_[np.ones(10), np.full(7, 0.45)] for a in critics}
    bad = {a: expert_genome() + np.r_[np.zeros(10), np.full(7, 8.0)] for a in critics}  # lean
    survivor = rollout(env, "fuzzy", good, critics, seed=1, max_time_s=3.0)
    faller = rollout(env, "fuzzy", bad, critics, seed=1, max_time_s=3.0)
    later = rollout(env, "fuzzy", {a: expert_genome() + np.r_[np.zeros(10), np.full(7, 5.0)]
                                   for a in critics}, critics, seed=1, max_time_s=3.0)
    env.close()
    assert faller.fell and not survivor.fell
    assert later.fell and later.walk_time_s > faller.walk_time_s  # a smaller lean falls later
    for a in critics:
        assert faller.agents[a].fitness < survivor.agents[a].fitness
        assert faller.agents[a].fitness < later.agents[a].fitness  # the later faller ranks above


def test_a_rollout_takes_one_actor_kind_per_agent():
    from biped_marl.agents.asn import expert_genome
    from biped_marl.agents.critics import FuzzyCritic
    from biped_marl.env import BipedWalkEnv
    env = BipedWalkEnv(max_walk_time_s=10.0)
    critic = FuzzyCritic.from_table4("crisp").to_dict()
    critics = {"agent_x": critic, "agent_y": critic}
    linear = {a: np.array([3.0, 1.0]) for a in critics}
    walks = {}
    for name, kinds, genomes in [
            ("linear", "linear", linear),
            ("linear by agent", {"agent_x": "linear", "agent_y": "linear"}, linear),
            ("mixed", {"agent_x": "linear", "agent_y": "fuzzy"},
             {"agent_x": linear["agent_x"], "agent_y": expert_genome()}),
            ("expert", "fuzzy", {a: expert_genome() for a in critics})]:
        r = rollout(env, kinds, genomes, critics, seed=2, max_time_s=3.0)
        walks[name] = r.agents["agent_x"].transitions["x"].tobytes()
    env.close()
    assert walks["linear by agent"] == walks["linear"]
    assert walks["mixed"] != walks["linear"] and walks["mixed"] != walks["expert"]


@pytest.mark.parametrize("argv, match", [
    (["--agent", "gafrl-z"], "unknown agent type"),
    (["--population", "1"], "population"),
    (["--crossover-probability", "1.5"], "crossover"),
    (["--mutation-probability", "-0.2"], "mutation"),
    (["--workers", "0"], "workers"),
    (["--window-s", "0"], "window"),
    (["--agent", "gafrl-b", "--feedback", "fuzzy"], "contradicts"),
    (["--address", "127.0.0.1:1"], "unreachable"),
])
def test_bad_configs_are_refused_before_ray_starts(argv, match, capsys):
    import ray
    with pytest.raises(SystemExit) as exc:
        parse_train_args(argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err
    assert not ray.is_initialized()


def test_joins_a_ray_head_on_loopback(tmp_path, two_worker_run):
    from conftest import free_port, ray_head

    port = free_port()
    # the head keeps its files (and its address file) in the suite's RAY_TMPDIR, never in
    # the machine's default Ray folder, where a user's plain ray.init() would find a dead cluster
    temp_dir = Path(os.environ["RAY_TMPDIR"]) / "head"
    with ray_head(port, temp_dir, "--include-dashboard=false") as head:
        deadline = time.time() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.time() > deadline or head.poll() is not None:
                    raise RuntimeError("ray start --head did not come up")
                time.sleep(0.5)
        time.sleep(2.0)  # the GCS port opens before the raylet has registered
        out = _train(tmp_path, "joined", "--address", f"127.0.0.1:{port}")
    assert _csv(out) == _csv(two_worker_run)
    config = (out / "config.json").read_text()
    assert f"127.0.0.1:{port}" in config
    assert (temp_dir / "ray_current_cluster").exists()  # the head's address file stayed here


@pytest.mark.slow
def test_gafrl_eval_on_the_expert(tmp_path, capsys):
    from biped_marl.workers.cli import eval_main
    gif = tmp_path / "walk.gif"
    rows = eval_main(["--policy", "expert", "--seeds", "2", "--max-walk-time-s", "3",
                      "--out", str(tmp_path), "--record", str(gif), "--record-seconds", "0.5"])
    assert len(rows) == 2 and all(r["walk_time_s"] > 0 for r in rows)
    assert (tmp_path / "eval.csv").exists() and (tmp_path / "eval_zmp_seed0.csv").exists()
    assert "success" in capsys.readouterr().out
    from PIL import Image
    with Image.open(gif) as image:
        assert image.n_frames > 3


def test_gafrl_eval_replays_a_trained_policy(two_worker_run, tmp_path):
    from biped_marl.workers.cli import eval_main
    rows = eval_main(["--policy", str(two_worker_run), "--seeds", "1", "--run-seed", "3",
                      "--max-walk-time-s", "3", "--out", str(tmp_path)])
    import pandas as pd
    held_out = pd.read_csv(two_worker_run / "held_out.csv")
    assert rows[0]["walk_time_s"] == pytest.approx(held_out["walk_time_s"][0])


@pytest.mark.slow
def test_frl_run_learns_online_through_the_pool(tmp_path):
    out = tmp_path / "frl"
    summary = train_main(["--agent", "frl-b", "--seed", "1", "--out", str(out), "--workers", "1",
                          "--max-generations", "2", "--max-walk-time-s", "3",
                          "--held-out-seeds", "1", "--keep-going", "--quiet"])
    import pandas as pd
    rows = pd.read_csv(out / "generations.csv")
    assert len(rows) == 2 and (rows["episodes_total"] == [1, 2]).all()
    first = np.load(out / "export_initial.npz")
    last = np.load(out / "export_final.npz")
    key = "agent_x/critic/consequent_values"
    assert not np.array_equal(first[key], last[key])  # the critic learned
    assert summary["iterations"] == 2


@pytest.mark.slow
def test_reproduction_over_run_seeds_from_real_runs(tmp_path, capsys):
    """A tiny reproduction: paper and robust runs over two and one run seeds, the CMA-ES
    baseline, Table 5 with its statistics, the ordering tests and the figures; a second
    call skips every finished run and names it."""
    import pandas as pd

    from biped_marl.workers.reporting.reproduce import ReproduceArgs, run_all
    args = ReproduceArgs(out=str(tmp_path / "paper"), run_seeds="0-1", robust_run_seeds="0",
                         baseline_run_seeds="0", frl=False)
    tiny = {"population": 4, "window_s": 0.5, "max_generations": 2, "max_walk_time_s": 2.0,
            "held_out_seeds": 2, "scenarios": 1, "validation_seeds": 1, "stop_on_success": False}
    records = run_all(args, overrides=tiny)
    assert len(records) == 4 * 2 + 6  # paper: 4 types x 2 seeds; robust: 3 GAFRL + 3 baselines
    import ray
    assert not ray.is_initialized()  # the one local Ray of the runs is shut down after them
    out = tmp_path / "paper"
    assert (out / "paper" / "gafrl-c-seed1" / "summary.json").exists()
    assert (out / "robust" / "cmaes-fuzzy-seed0" / "summary.json").exists()
    table = pd.read_csv(out / "table5.csv")
    assert len(table) == 4 + 6
    paper_c = table[(table["agent"] == "gafrl-c") & (table["protocol"] == "paper")].iloc[0]
    assert paper_c["paper_case_iterations"] == 33 and paper_c["run_seeds"] == "0,1"
    assert paper_c["held_out"].endswith("/4")  # pooled over the two seeds
    ordering = pd.read_csv(out / "ordering.csv")
    assert list(ordering["claim"])[:3] == ["gafrl-c faster than gafrl-b",
                                           "gafrl-b faster than gafrl-a",
                                           "gafrl-a faster than garl"]
    assert ordering["p_value"].between(0, 1).all()
    for name in ("fig10_output_mfs.png", "fig11_learning_curves.png",
                 "fig12_ga_vs_frl_vs_cmaes.png", "fig13_zmp_type_b.png", "fig14_zmp_type_c.png"):
        assert (out / name).stat().st_size > 10_000, name
    curves = pd.read_csv(out / "learning_curves.csv")  # every robust learner, start and end
    assert set(curves["agent"]) == {"gafrl-a", "gafrl-b", "gafrl-c", "garl", "cmaes-fuzzy",
                                    "ga-linear"}
    assert (curves.groupby("agent")["point_s"].min() == 0).all()
    assert (out / "learning_curves.png").stat().st_size > 10_000
    readme = (out / "README.md").read_text()
    assert "Table 5 over run seeds" in readme and "## What it shows" in readme
    assert "against the references' on the same seeds" in readme and "(expert " in readme
    assert table["expert_held_out"].notna().all()  # walked beside every champion
    assert paper_c["expert_held_out"].endswith("/4") and paper_c["linear_held_out"].endswith("/4")
    cost = pd.read_csv(out / "cost.csv")  # where the time went, per run and per type
    assert len(cost) == len(records) and (cost["held_out_wall_s"] > 0).all()
    assert (cost["training_wall_s"] > 0).all() and (cost["held_out_sim_s"] > 0).all()
    by_type = pd.read_csv(out / "cost_by_type.csv")
    assert by_type["runs"].sum() == len(records)
    assert abs(by_type["training_sim_s"].sum() - cost["training_sim_s"].sum()) < 1.0
    assert "Where the time went" in (out / "README.md").read_text()
    capsys.readouterr()
    again = run_all(args, overrides=tiny)
    printed = capsys.readouterr().out
    assert printed.count("finished before, skipped") == len(records)
    assert again == records
    # --report-only tabulates the finished runs and names the others, training nothing
    from dataclasses import replace
    partial = run_all(replace(args, run_seeds="0-2", report_only=True), overrides=tiny)
    assert partial == records
    assert capsys.readouterr().out.count("not finished, left out") == 4
    assert not (out / "paper" / "garl-seed2").exists()
    # a finished run of another config is refused before anything trains, naming the field
    from biped_marl.workers.cli import reproduce_cli as main
    from biped_marl.workers.training.run_folder import RunFolderError
    config_path = out / "robust" / "gafrl-a-seed0" / "config.json"
    recorded = json.loads(config_path.read_text())
    recorded["config"]["overrides"]["mutation_range"] = 0.5  # as if finished with another --mutation-range
    config_path.write_text(json.dumps(recorded))
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    with pytest.raises(RunFolderError, match=r"robust/gafrl-a-seed0.*\['mutation_range'\]"):
        run_all(args, overrides=tiny)
    with pytest.raises(SystemExit) as exit_info:  # the CLI's plan is not the tiny one
        main(["--out", str(out), "--run-seeds", "0-1", "--robust-run-seeds", "0",
              "--baseline-run-seeds", "0", "--no-frl"])
    assert exit_info.value.code == 2
    assert "holds a finished run of another config" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


@pytest.mark.slow
def test_a_local_ray_start_that_timed_out_is_retried(monkeypatch, capsys):
    import ray

    real_init, calls = ray.init, []

    def init_that_times_out_once(*args, **kwargs):
        calls.append(kwargs)
        if len(calls) == 1:  # what Ray raises when the raylet misses its startup wait
            raise Exception("The current node timed out during startup. This could happen "
                            "because some of the raylet failed to startup")
        return real_init(*args, **kwargs)

    monkeypatch.setattr(ray, "init", init_that_times_out_once)
    env_config = parse_train_args([])[0].env_config_dict()
    with WorkerPool(env_config, workers=1) as pool:
        assert pool.size == 1 and len(pool.pids()) == 1
    assert len(calls) == 2 and calls[1]["num_cpus"] == 1
    assert "timed out (attempt 1 of 3); retrying" in capsys.readouterr().out
    assert not ray.is_initialized()


@pytest.mark.slow
def test_other_ray_start_errors_are_not_retried(monkeypatch):
    import ray

    calls = []

    def init_that_fails(*args, **kwargs):
        calls.append(kwargs)
        raise RuntimeError("no room for the object store")

    monkeypatch.setattr(ray, "init", init_that_fails)
    env_config = parse_train_args([])[0].env_config_dict()
    with pytest.raises(RuntimeError, match="object store"):
        WorkerPool(env_config, workers=1).start()
    assert len(calls) == 1


def test_a_cluster_join_whose_gcs_did_not_answer_is_retried(monkeypatch, capsys):
    import ray

    from biped_marl.workers.pool import ray_pool as pool_module

    calls = []

    def init_that_fails_once(*args, **kwargs):
        calls.append(kwargs)
        if len(calls) == 1:  # what Ray raises when the head's GCS does not answer in time
            raise ConnectionError("Failed to connect to Ray cluster at 127.0.0.1:6379")

    monkeypatch.setattr(ray, "init", init_that_fails_once)
    monkeypatch.setattr(pool_module, "JOIN_PAUSE_S", 0.0)
    pool_module._join_cluster("127.0.0.1:6379")
    assert [c["address"] for c in calls] == ["127.0.0.1:6379"] * 2
    assert "(attempt 1 of 3" in capsys.readouterr().out


def test_a_cluster_that_never_answers_is_named(monkeypatch):
    import ray

    from biped_marl.workers.pool import ray_pool as pool_module

    calls = []

    def init_that_fails(*args, **kwargs):
        calls.append(kwargs)
        raise ConnectionError("Failed to connect to Ray cluster at 127.0.0.1:6379")

    monkeypatch.setattr(ray, "init", init_that_fails)
    monkeypatch.setattr(pool_module, "JOIN_PAUSE_S", 0.0)
    with pytest.raises(ConnectionError, match="could not join the Ray cluster at "
                                              "'127.0.0.1:6379' in 3 tries"):
        pool_module._join_cluster("127.0.0.1:6379")
    assert len(calls) == pool_module.JOIN_ATTEMPTS


def test_the_progress_line_says_how_busy_the_pool_was():
    from biped_marl.workers.training.progress import busy_share

    timing = {"rollout_compute_s": 3.0, "champion_compute_s": 1.0, "total_s": 4.0}
    assert busy_share(timing, 2) == pytest.approx(0.5)
    assert busy_share(timing, 1) == pytest.approx(1.0)
    assert busy_share({"total_s": 1.0}, 2) is None  # a timing without compute times


def test_work_beside_the_pool_runs_joins_and_hands_back_its_error():
    from biped_marl.workers.training.generation import run_beside

    seen = []
    handle = run_beside(lambda: seen.append(sum(range(1000))))
    assert handle.join() >= 0.0 and seen == [499500]

    def fails():
        raise ValueError("critic diverged")

    with pytest.raises(ValueError, match="critic diverged"):
        run_beside(fails).join()
