"""Sizing for a cluster: the knobs that follow the worker count, and the scaling model's
virtual pool (``benchmarks/pool_scaling_model.py``) scheduling as the real pool does."""

import importlib.util
from dataclasses import dataclass
from pathlib import Path

import pytest

from biped_marl.workers.cli import parse_train_args
from biped_marl.workers.pool.scaling import BASE_WORKERS, WINDOWS_PER_WORKER, sized_for

MODEL = Path(__file__).resolve().parents[1] / "benchmarks" / "pool_scaling_model.py"


def _model():
    spec = importlib.util.spec_from_file_location("pool_scaling_model", MODEL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_search_grows_with_the_pool_beyond_the_base():
    assert sized_for(1) == sized_for(BASE_WORKERS) == (20, 6)
    previous = 0
    for workers in (17, 32, 64, 128, 1000):
        population, scenarios = sized_for(workers)
        windows = 2 * population * scenarios
        assert windows >= WINDOWS_PER_WORKER * workers and population % 2 == 0
        assert population >= previous
        previous = population
    with pytest.raises(ValueError, match="size-for-workers"):
        sized_for(0)


def test_size_for_workers_is_recorded_in_the_config_and_refuses_a_clash(capsys):
    config, _, _ = parse_train_args(["--size-for-workers", "64", "--out", "x"])
    assert (config.options.population, config.options.scenarios) == sized_for(64)
    command = config.command()
    assert command[command.index("--population") + 1] == str(sized_for(64)[0])
    for clash in (["--population", "30"], ["--scenarios", "4"], ["--protocol", "paper"]):
        with pytest.raises(SystemExit):
            parse_train_args(["--size-for-workers", "64", *clash, "--out", "x"])
        assert "size-for-workers" in capsys.readouterr().err


@dataclass
class _Result:
    index: int
    compute_s: float


def test_the_virtual_pool_schedules_maps_on_demand_and_streams_in_finish_order():
    model = _model()
    tasks = [("rollout", {"seed": k, "index": k}) for k in range(6)]
    durations = [3.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    results = {model.task_key(t): _Result(99, d) for t, d in zip(tasks, durations)}
    pool = model.SimulatedPool(2, results)
    out = pool.map(tasks)
    assert [r.index for r in out] == list(range(6))  # the task's index, in task order
    assert pool.split["windows_s"] == pytest.approx(4.0)  # 3 | 1+1+1+1 (+ nothing)
    with pool.stream() as stream:
        for key, task in enumerate(tasks[:3]):
            stream.put(key, task)
        # tasks put one at a time go to the idle worker first: 0 on worker 0 (0–3 s),
        # 1 on worker 1 (0–1 s), 2 second on worker 0 (3–4 s)
        first, _ = stream.next()
        assert first == 1
        assert stream.drop(lambda key: key == 2) == 0  # handed to worker 0 already
        assert [stream.next()[0], stream.next()[0]] == [0, 2]
    assert pool.split["race_s"] == pytest.approx(4.0, abs=0.05)


def test_the_virtual_pool_estimates_a_walk_it_never_saw():
    model = _model()
    seen = ("rollout", {"seed": 1, "index": 0})
    unseen = ("rollout", {"seed": 2, "index": 1})
    pool = model.SimulatedPool(1, {model.task_key(seen): _Result(0, 2.0)})
    with pool.stream() as stream:
        stream.put("a", seen)
        stream.put("b", unseen)
        assert stream.next()[0] == "a"
        key, result = stream.next()
    assert key == "b" and result is None and pool.estimated_walks == 1
    assert pool.split["race_s"] == pytest.approx(4.0, abs=0.05)  # 2 s + the median, 2 s


def test_the_virtual_pool_learns_windows_as_they_come_and_ends_on_its_clock():
    """The virtual learner learns each window when it is fed, in task order, and its
    updates end on the virtual clock one after the other from when the window came."""
    import time
    from types import SimpleNamespace

    from biped_marl.workers.pool.simulated import SimulatedPool

    def learn(critic, transitions):
        time.sleep(0.02)
        critic.append(transitions)

    pool = SimulatedPool(1, {})
    critics = {"agent_x": []}
    learner = pool.learner(learn, critics, ["agent_x"] * 3, [b"a", b"b", b"c"])
    window = [SimpleNamespace(agents={"agent_x": SimpleNamespace(transitions=n)})
              for n in range(3)]
    learner.feed(1, window[1])  # waits for window 0
    assert critics["agent_x"] == [] and learner.fed == 1
    learner.feed(0, window[0])
    learner.feed(2, window[2])
    assert critics["agent_x"] == [0, 1, 2] and not learner.done  # the clock has not moved
    clock = pool.clock
    assert learner.join() == pytest.approx(0.06, abs=0.03)
    # the learning's real time was kept off the clock until the join, which waited for it
    assert pool.clock == pytest.approx(clock + 0.06, abs=0.03) and learner.done
    assert pool.split["driver_s"] >= 0.04


def test_the_virtual_map_hands_each_result_over_when_its_chunk_finishes():
    """A map's on_result is told each window at its chunk's virtual finish: a learner fed
    there has learned the first windows long before the map ends."""
    from types import SimpleNamespace

    from biped_marl.workers.pool.simulated import SimulatedPool, task_key

    @dataclass
    class Window:
        index: int
        compute_s: float
        agents: dict

    tasks = [("rollout", {"seed": k, "index": k}) for k in range(4)]
    results = {task_key(t): Window(99, d, {"agent_x": SimpleNamespace(transitions=k)})
               for k, (t, d) in enumerate(zip(tasks, [1.0, 1.0, 1.0, 5.0]))}
    pool = SimulatedPool(2, results)
    seen = []
    learner = pool.learner(lambda critic, t: critic.append(t), {"agent_x": seen},
                           ["agent_x"] * 4, [task_key(t) for t in tasks])
    arrivals = []

    def told(n, result):
        arrivals.append((n, pool.arrival))
        learner.feed(n, result)

    pool.map(tasks, on_result=told)
    # chunks of one task on 2 workers: 0 (0-1 s), 1 (0-1 s), 2 (1-2 s), 3 (1-6 s)
    assert [n for n, _ in arrivals] == [0, 1, 2, 3]
    assert [round(a - arrivals[0][1] + 1.0, 2) for _, a in arrivals] == [1.0, 1.0, 2.0, 6.0]
    assert seen == [0, 1, 2, 3] and pool.arrival is None
    clock = pool.clock  # the map's end: the last window came in then, and took a moment
    learner.join()
    assert learner.done and pool.clock == pytest.approx(clock, abs=0.01)
