"""PPO through RLlib on biped_walk_v1's PettingZoo API: the learner a practitioner tries first.

    pip install ".[rl]"
    python benchmarks/ppo_baseline.py --setting paper --seed 0 --out results/ppo/paper-seed0

It trains RLlib's PPO on the new API stack, one policy per agent (``policy_mapping_fn`` by
agent id), on ``biped_walk_v1.parallel_env(...)`` wrapped in RLlib's
``ParallelPettingZooEnv``: the route a user takes, with nothing of the project's training
code. It runs for a budget of simulated seconds (env steps over the control rate), logs the
learning curve against them (``progress.csv``) and saves its state after every iteration as
numbers (``state/``: npz and JSON, no pickle), so that a killed run resumes with ``--resume``.

RLlib's pitfalls, handled:
- **Normalised actions.** With ``normalize_actions`` (RLlib's default) the module's output is
  a Gaussian over [−1, 1], not an action. The exported policy is the Gaussian's mean,
  clipped to [−1, 1] and unsquashed to the env's box, as RLlib's module-to-env connector
  does (``biped_marl.agents.mlp_actor``); ``--raw-actions`` learns in the box's own units.
- **Agents leave at termination.** A fall terminates both agents; ``ParallelPettingZooEnv``
  passes PettingZoo's per-agent dicts and RLlib's ``__all__``, and the episode ends there.
- **Truncation is not failure.** The 120 s truncation sets ``truncated``, never
  ``terminated``; RLlib's new stack bootstraps the value of a truncated episode's last
  observation (its GAE connector), so a walk cut off by time is not taught as a fall.

At every point of ``CURVE_POINTS_S`` and at the end, the mean-action policy is exported as a
``policy.json`` of actor kind ``mlp`` (``snapshots/``; the last one also as the folder's
``policy.json``), which ``gafrl-eval``, ``benchmarks/push_recovery.py`` and
``benchmarks/preset_walks.py`` walk by folder name. ``--evaluate`` (run after training, or
alone on a finished folder) walks the snapshots on the run seed's held-out seeds through the
project's evaluator (``workers.reporting.outside_runs``): ``curve.csv`` and ``held_out.csv`` in the
format of every other learner, so ``gafrl-curves`` reports them beside GAFRL.

The reward is Table 4's fuzzy feedback (``--feedback``): in [−1, 1], positive while the ZMP
tracks well, so a longer walk earns more. Eq. 12's crisp feedback is 0 at best and −1
otherwise, so under it a return is never above 0 and an early fall ends the penalties: PPO
would be taught that falling is cheap (docs/experiments/ppo.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rllib_io import (check_runner_weights, export_mlp_policy, fall_reward_env, load_state,
                      save_state)

SETTINGS = {"paper": {"obs_mode": "paper", "action_mode": "swing"},
            "full": {"obs_mode": "full", "action_mode": "joints"}}
"""The two settings: (a) the paper's observation and the swing action, like for like with
GAFRL; (b) the full observation (joints, trunk, contacts) and per-joint offsets."""
CURVE_POINTS_S = (0.0, 7000.0, 14000.0, 28000.0, 42000.0)
"""Simulated times (s) of the exported snapshots before the end (those of the GAFRL curves,
``workers.training.curve``)."""
CONTROL_HZ = 60
"""The env's default control rate: one env step is 1/60 simulated second."""
AGENTS = ("agent_x", "agent_y")
RESTORE_TIMEOUT_S = 120.0
"""How long a resume waits for the env runners to take the restored weights (s)."""


@dataclass(frozen=True)
class PpoRun:
    """One PPO run (``--help`` shows each as an option)."""

    setting: str = "paper"
    """"paper" (2 inputs, swing action) or "full" (full observation, joints action)."""
    seed: int = 0
    """Run seed: RLlib's seed (torch, sampling, the env runners' first resets) and the
    held-out seeds walked by ``--evaluate``."""
    sim_seconds: float = 56000.0
    """Budget (simulated s): training stops after the iteration that reaches it."""
    feedback: str = "fuzzy"
    """The env's reward: "fuzzy" (Table 4) or "crisp" (Eq. 12)."""
    env_runners: int = 2
    """RLlib env runners (one process each) sampling in parallel."""
    lr: float = 3e-4
    """Adam learning rate."""
    gamma: float = 0.99
    """Discount per control step (1/60 s): a horizon of about 1.7 s."""
    lambda_: float = 0.95
    """GAE λ."""
    clip_param: float = 0.2
    """PPO's ratio clip."""
    entropy_coeff: float = 0.0
    """Entropy bonus."""
    train_batch: int = 4000
    """Env steps per iteration (each agent gives one sample per env step)."""
    minibatch: int = 256
    """SGD minibatch (samples)."""
    epochs: int = 10
    """SGD passes over each batch."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the policy and value networks (tanh)."""
    fall_reward: str = "absorbing"
    """The reward of the step that falls: "absorbing" (the fall is a state of −1 at every
    later step, as the project's fitness counts it: −1/(1 − γ) at once) or "once" (the
    env's own −1, which makes an early fall cheap whenever walking earns less than 0)."""
    raw_actions: bool = True
    """Learn in the box's own units (degrees; ``normalize_actions=False`` and clipping)
    instead of RLlib's default normalised actions (``--normalized-actions``): the initial
    exploration noise is then 1° instead of the box's half width, 10°, under which every
    walk falls within seconds (docs/experiments/ppo.md, the trials on run seed 0)."""


def env_config(run: PpoRun) -> dict:
    """The env's keyword arguments for a run."""
    return {**SETTINGS[run.setting], "feedback": run.feedback}


def check(run: PpoRun) -> None:
    """ValueError naming the field and what was expected."""
    if run.setting not in SETTINGS:
        raise ValueError(f"setting must be one of {sorted(SETTINGS)}, got {run.setting!r}")
    if run.fall_reward not in ("absorbing", "once"):
        raise ValueError(f"fall_reward must be 'absorbing' or 'once', got {run.fall_reward!r}")
    if not 0 < run.gamma < 1:
        raise ValueError(f"gamma must lie in (0, 1), got {run.gamma!r}")
    if run.feedback not in ("fuzzy", "crisp"):
        raise ValueError(f"feedback must be 'fuzzy' or 'crisp', got {run.feedback!r}")
    if not (run.sim_seconds > 0 and math.isfinite(run.sim_seconds)):
        raise ValueError(f"sim_seconds must be a finite number > 0 (s), got {run.sim_seconds!r}")
    if run.seed < 0:
        raise ValueError(f"seed must be >= 0, got {run.seed!r}")
    for name in ("env_runners", "train_batch", "minibatch", "epochs"):
        if getattr(run, name) < 1:
            raise ValueError(f"{name} must be >= 1, got {getattr(run, name)!r}")
    if run.minibatch > 2 * run.train_batch or not run.hidden or min(run.hidden) < 1:
        raise ValueError("minibatch must be at most a batch's samples and hidden sizes >= 1")


def build_algorithm(run: PpoRun):
    """RLlib's PPO on the new API stack, one module per agent."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    from biped_marl import biped_walk_v1

    fall = -1.0 / (1.0 - run.gamma) if run.fall_reward == "absorbing" else None
    register_env("biped_walk_v1", lambda cfg: ParallelPettingZooEnv(
        fall_reward_env(biped_walk_v1.parallel_env(**cfg), fall)))
    model = DefaultModelConfig(fcnet_hiddens=list(run.hidden), fcnet_activation="tanh",
                               vf_share_layers=False)
    config = (PPOConfig()
              .environment("biped_walk_v1", env_config=env_config(run),
                           normalize_actions=not run.raw_actions,
                           clip_actions=run.raw_actions)
              .env_runners(num_env_runners=run.env_runners, num_envs_per_env_runner=1,
                           num_cpus_per_env_runner=1)
              .multi_agent(policies=set(AGENTS),
                           policy_mapping_fn=lambda agent_id, *args, **kwargs: agent_id)
              .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={
                  a: RLModuleSpec(model_config=model) for a in AGENTS}))
              .training(lr=run.lr, gamma=run.gamma, lambda_=run.lambda_,
                        clip_param=run.clip_param, entropy_coeff=run.entropy_coeff,
                        train_batch_size_per_learner=run.train_batch,
                        minibatch_size=run.minibatch, num_epochs=run.epochs)
              .learners(num_learners=0)
              .debugging(seed=run.seed))
    return config.build_algo()


def export_policy(algo, run: PpoRun, path: Path) -> None:
    """Both agents' mean-action policies as a policy.json (actor kind ``mlp``)."""
    from biped_marl import biped_walk_v1

    export_mlp_policy(algo, biped_walk_v1.parallel_env(**env_config(run)), run.raw_actions,
                      np.random.default_rng(np.random.SeedSequence([run.seed, 51])),
                      policy_env(run), path)


def policy_env(run: PpoRun) -> dict:
    """The env a policy file records (the evaluators' plain env dict): the training task,
    the run's observation and action modes."""
    from biped_marl.tasks import PRESETS

    return {"feedback": run.feedback, "disturbances": PRESETS["default"].to_dict(),
            "control_hz": CONTROL_HZ, "max_walk_time_s": 120.0, **SETTINGS[run.setting]}


# ---------------------------------------------------------------- training
PROGRESS_COLUMNS = ["iteration", "sim_seconds", "wall_s", "episodes", "episode_return_mean",
                    "episode_walk_s_mean"]
"""progress.csv: per iteration, the simulated seconds so far (s), the run's wall time (s),
the episodes ended in it, their mean return (both agents' sum) and mean length (s)."""


def iteration_row(result: dict, iteration: int, sim_seconds: float, wall_s: float) -> dict:
    """One line of progress.csv from an RLlib result."""
    runners = result.get("env_runners", {})
    length = runners.get("episode_len_mean", math.nan)
    episodes = runners.get("num_episodes", 0)  # NaN in an iteration where none ended
    return {"iteration": iteration, "sim_seconds": sim_seconds, "wall_s": wall_s,
            "episodes": int(episodes) if math.isfinite(episodes or 0) else 0,
            "episode_return_mean": float(runners.get("episode_return_mean", math.nan)),
            "episode_walk_s_mean": float(length) / CONTROL_HZ}


def snapshot_name(point_s: float) -> str:
    return f"policy_{int(point_s):06d}s.json"


def take_snapshot(algo, run: PpoRun, snapshots: Path, progress: dict, point_s: float) -> None:
    """Export the policy of curve point ``point_s`` and list it in snapshots/index.json."""
    from biped_marl.workers.evaluation import artifacts

    export_policy(algo, run, snapshots / snapshot_name(point_s))
    progress["points"].append(point_s)
    progress["snapshots"].append({"point_s": point_s, "iteration": progress["iteration"],
                                  "sim_seconds": progress["sim_steps"] / CONTROL_HZ,
                                  "file": snapshot_name(point_s)})
    artifacts.atomic_write(snapshots / "index.json",
                           json.dumps(progress["snapshots"], indent=2) + "\n")


def train(run: PpoRun, out: Path, resume: bool, quiet: bool = False) -> dict:
    """Train to the budget, exporting the curve's snapshots; returns the run's progress."""
    import ray

    prepare_folder(run, out, resume)
    ray.init(num_cpus=run.env_runners + 1, include_dashboard=False, log_to_driver=False)
    try:
        algo = build_algorithm(run)
        progress, rows = {"iteration": 0, "sim_steps": 0, "wall_s": 0.0, "points": [],
                          "snapshots": []}, []
        if resume and (out / "state" / "state.json").exists():
            progress, rows = restore(algo, out)
        if run.sim_seconds not in progress["points"]:
            iterate(algo, run, out, progress, rows, quiet)
        algo.stop()
    finally:
        ray.shutdown()
    return progress


def prepare_folder(run: PpoRun, out: Path, resume: bool) -> None:
    """Check that ``out`` is new, or (``resume``) holds this very run; write run.json."""
    if (out / "run.json").exists():
        if not resume:
            raise SystemExit(f"{out} already holds a run; pass --resume to continue it")
        recorded = json.loads((out / "run.json").read_text())["run"]
        if recorded != _plain_run(run):
            raise SystemExit(f"{out} holds a run of other settings: {recorded}")
        return
    (out / "snapshots").mkdir(parents=True, exist_ok=True)
    (out / "run.json").write_text(json.dumps(run_record(run), indent=2) + "\n")


def restore(algo, out: Path) -> tuple[dict, list[dict]]:
    """The learner's weights and optimizer from ``state/``, synced to the env runners,
    and the progress rows up to that iteration."""
    import pandas as pd

    state, progress = load_state(out / "state")
    algo.set_state({"learner_group": state["learner_group"]})
    # wait for the env runners: a sync without a timeout is fire-and-forget
    algo.env_runner_group.sync_weights(from_worker_or_learner_group=algo.learner_group,
                                       inference_only=True, timeout_seconds=RESTORE_TIMEOUT_S)
    check_runner_weights(algo, state, AGENTS)
    rows = pd.read_csv(out / "progress.csv").to_dict("records")
    return progress, [r for r in rows if r["iteration"] <= progress["iteration"]]


def iterate(algo, run: PpoRun, out: Path, progress: dict, rows: list[dict],
            quiet: bool) -> None:
    """Train iterations until the budget, snapshotting each curve point as it is reached
    and saving the state after every iteration; then the final policy."""
    import pandas as pd

    snapshots = out / "snapshots"
    started = time.perf_counter() - progress["wall_s"]
    while True:
        sim_s = progress["sim_steps"] / CONTROL_HZ
        for p in CURVE_POINTS_S:
            if p < run.sim_seconds and p not in progress["points"] and sim_s >= p:
                take_snapshot(algo, run, snapshots, progress, p)
        if sim_s >= run.sim_seconds:
            break
        result = algo.train()
        progress["iteration"] += 1
        progress["sim_steps"] += int(result["env_runners"]["num_env_steps_sampled"])
        progress["wall_s"] = time.perf_counter() - started
        rows.append(iteration_row(result, progress["iteration"],
                                  progress["sim_steps"] / CONTROL_HZ, progress["wall_s"]))
        pd.DataFrame(rows, columns=PROGRESS_COLUMNS).to_csv(out / "progress.csv", index=False)
        save_state(out / "state", algo.get_state(components="learner_group"), progress)
        if not quiet:
            r = rows[-1]
            print(f"iter {r['iteration']:4d}  {r['sim_seconds']:8.0f}/{run.sim_seconds:.0f} "
                  f"sim-s  return {r['episode_return_mean']:8.1f}  walk "
                  f"{r['episode_walk_s_mean']:6.1f} s  wall {r['wall_s']:6.0f} s", flush=True)
    take_snapshot(algo, run, snapshots, progress, run.sim_seconds)
    save_state(out / "state", algo.get_state(components="learner_group"), progress)
    (out / "policy.json").write_bytes((snapshots / snapshot_name(run.sim_seconds)).read_bytes())


def _plain_run(run: PpoRun) -> dict:
    return json.loads(json.dumps(dataclasses.asdict(run)))


def run_record(run: PpoRun) -> dict:
    """run.json: the settings, the versions of RLlib and torch, the project's commit."""
    from importlib import metadata

    from biped_marl.workers.evaluation import artifacts

    return {"learner": f"ppo-{run.setting}", "run": _plain_run(run),
            "command": command(run), "commit": artifacts.git_commit(),
            "versions": {n: metadata.version(n) for n in ("ray", "torch", "numpy")}}


def command(run: PpoRun) -> str:
    """The command line that trains this run (every field off its default)."""
    default = PpoRun()
    parts = ["python benchmarks/ppo_baseline.py"]
    for f in dataclasses.fields(PpoRun):
        value = getattr(run, f.name)
        if value != getattr(default, f.name):
            flag = "--" + f.name.rstrip("_").replace("_", "-")
            if f.name == "raw_actions":
                flag = "--normalized-actions"
            parts += [flag] if f.type in ("bool", bool) else \
                [flag, ",".join(map(str, value)) if isinstance(value, tuple) else str(value)]
    return " ".join(parts)


def parse(argv: list[str] | None = None) -> tuple[PpoRun, argparse.Namespace]:
    """The run and the CLI's own options."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    d = PpoRun()
    for f in dataclasses.fields(PpoRun):
        flag = "--" + f.name.rstrip("_").replace("_", "-")
        if f.name == "raw_actions":
            p.add_argument("--normalized-actions", dest=f.name, action="store_false",
                           help="learn on RLlib's normalised actions (its default)")
        elif f.type in ("bool", bool):
            p.add_argument(flag, dest=f.name, action="store_true")
        elif f.name == "hidden":
            p.add_argument(flag, dest=f.name, default=",".join(map(str, d.hidden)),
                           help="comma-separated hidden sizes")
        else:
            kind = type(getattr(d, f.name))
            p.add_argument(flag, dest=f.name, type=kind, default=getattr(d, f.name))
    p.add_argument("--out", required=True, help="the run folder")
    p.add_argument("--resume", action="store_true",
                   help="continue a killed run (a new folder starts one, so that a loop of runs "
                        "can be started again as it is)")
    p.add_argument("--evaluate", action="store_true",
                   help="after training, walk the snapshots on the held-out seeds")
    p.add_argument("--evaluate-only", action="store_true",
                   help="walk a finished folder's snapshots; train nothing")
    p.add_argument("--workers", type=int, default=2, help="walkers of the evaluation")
    p.add_argument("--reference-cache", default=None,
                   help="where the expert's and the law's walks are cached (default: the "
                        "run folder; the robust runs use results/paper/references)")
    p.add_argument("--quiet", action="store_true")
    ns = p.parse_args(argv)
    values = {f.name: getattr(ns, f.name) for f in dataclasses.fields(PpoRun)}
    try:
        values["hidden"] = tuple(int(v) for v in str(values["hidden"]).split(","))
        run = PpoRun(**values)
        check(run)
    except ValueError as exc:
        p.error(str(exc))
    return run, ns


def main(argv: list[str] | None = None) -> int:
    run, ns = parse(argv)
    out = Path(ns.out)
    if not ns.evaluate_only:
        train(run, out, ns.resume, ns.quiet)
    if ns.evaluate or ns.evaluate_only:
        from biped_marl.workers.reporting.outside_runs import evaluate_snapshots

        evaluate_snapshots(out, workers=ns.workers, reference_cache=ns.reference_cache)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
