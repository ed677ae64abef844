"""RLlib on biped_walk_v1 without pickles: a learner's state as npz and JSON, a module's
mean action as the project's numpy MLP actor (``biped_marl.agents.mlp_actor``) in a
policy.json, and the env wrapper that makes a fall an absorbing state.

Used by ``benchmarks/ppo_baseline.py``; any RLlib run on biped_walk_v1 can export so.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def _flatten(tree, path=()):
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _flatten(value, path + (key,))
    else:
        yield path, tree


def _number(value):
    """JSON for the numpy scalars and arrays nested in lists (an optimizer's param groups)."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"the learner state holds a {type(value).__name__}, which has no JSON form")


def save_state(folder: Path, state: dict, progress: dict) -> None:
    """The learner's weights and optimizer as npz (arrays) and JSON (the rest), then the
    run's progress; each file is complete before it replaces the last."""
    folder.mkdir(parents=True, exist_ok=True)
    arrays, values = {}, []
    for path, value in _flatten(state):
        if isinstance(value, np.ndarray):
            arrays[f"a{len(arrays)}"] = (list(path), value)
        else:
            values.append([list(path), value.item() if isinstance(value, np.generic) else value])
    tmp = folder / "arrays.tmp.npz"
    np.savez(tmp, **{k: v for k, (_, v) in arrays.items()})
    tmp.replace(folder / "arrays.npz")
    record = {"arrays": {k: p for k, (p, _) in arrays.items()}, "values": values,
              "progress": progress}
    (folder / "state.tmp.json").write_text(json.dumps(record, default=_number))
    (folder / "state.tmp.json").replace(folder / "state.json")


def load_state(folder: Path) -> tuple[dict, dict]:
    """Inverse of :func:`save_state`: (state, progress)."""
    record = json.loads((folder / "state.json").read_text())
    state: dict = {}

    def put(path, value):
        node = state
        for key in path[:-1]:
            node = node.setdefault(key, {})
        node[path[-1]] = value
    with np.load(folder / "arrays.npz", allow_pickle=False) as arrays:
        for key, path in record["arrays"].items():
            put(path, arrays[key])
    for path, value in record["values"]:
        put(path, value)
    return state, record["progress"]


def actor_layers(module) -> list:
    """The (weight, bias) of the actor's linear layers, in order: the actor encoder's
    MLP, then the policy head; ValueError if the network is not tanh layers then linear."""
    import torch

    layers, activations = [], []
    for part in (module.encoder.actor_encoder.net.mlp, module.pi.net.mlp):
        for child in part:
            if isinstance(child, torch.nn.Linear):
                layers.append((child.weight.detach().cpu().double().numpy(),
                               child.bias.detach().cpu().double().numpy()))
            else:
                activations.append(type(child).__name__)
    if activations != ["Tanh"] * (len(layers) - 1):
        raise ValueError(f"expected tanh hidden layers and a linear head, got {activations}")
    return layers


def export_actor(module, action_space, raw_actions: bool):
    """The module's mean action as a numpy ``MlpActor``: the first half of the policy
    head's outputs (the rest are log standard deviations)."""
    from biped_marl.agents.mlp_actor import MlpActor

    layers = actor_layers(module)
    n = action_space.shape[0]
    weights = [w for w, _ in layers[:-1]] + [layers[-1][0][:n]]
    biases = [b for _, b in layers[:-1]] + [layers[-1][1][:n]]
    return MlpActor(weights, biases, action_space.low, action_space.high,
                    squash=not raw_actions)


def check_export(module, actor, observation_space, rng: np.random.Generator) -> float:
    """The largest gap between the torch module's mean and the numpy actor's on 64
    observations drawn in the observation box (or N(0, 1) where it is unbounded)."""
    import torch
    from ray.rllib.core.columns import Columns

    low = np.where(np.isfinite(observation_space.low), observation_space.low, -1.0)
    high = np.where(np.isfinite(observation_space.high), observation_space.high, 1.0)
    obs = rng.uniform(low, high, (64, low.size)).astype(np.float32)
    with torch.no_grad():
        out = module.forward_inference({Columns.OBS: torch.from_numpy(obs)})
    means = out[Columns.ACTION_DIST_INPUTS].double().numpy()[:, :actor.output_size]
    return float(max(np.max(np.abs(actor.mean(o) - m)) for o, m in zip(obs, means)))


def export_mlp_policy(algo, env, raw_actions: bool, rng: np.random.Generator,
                      env_dict: dict, path: Path) -> None:
    """Every agent's mean-action policy of ``algo`` (module ids = ``env``'s agents) as a
    policy.json of actor kind ``mlp`` recording ``env_dict``; RuntimeError when an
    exported mean differs from its torch module's by more than 1e-5 (``check_export``)."""
    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.evaluation.controllers import reference_critic

    genomes = {}
    for a in env.possible_agents:
        module = algo.get_module(a)
        actor = export_actor(module, env.action_space(a), raw_actions)
        gap = check_export(module, actor, env.observation_space(a), rng)
        if gap > 1e-5:
            raise RuntimeError(f"{a}: the exported actor's mean differs from the torch "
                               f"module's by {gap:.2e}")
        genomes[a] = actor.genome()
    critic = reference_critic()
    artifacts.write_policy(path, {"actor_kind": "mlp",
                                  "agents": {a: {"genome": g} for a, g in genomes.items()},
                                  "critics": {a: critic for a in genomes},
                                  "env": env_dict})


def fall_reward_env(env, fall: float | None):
    """``env`` (a ParallelEnv) with the reward of a falling step replaced by ``fall`` (None:
    the env's own); everything else passes through. Truncation is never a fall."""
    from pettingzoo.utils.wrappers import BaseParallelWrapper

    class FallReward(BaseParallelWrapper):
        def step(self, actions):
            obs, rewards, terminations, truncations, infos = self.env.step(actions)
            if fall is not None:
                rewards = {a: fall if terminations[a] else r for a, r in rewards.items()}
            return obs, rewards, terminations, truncations, infos

    return FallReward(env)


def check_runner_weights(algo, state: dict, agents: tuple[str, ...]) -> None:
    """RuntimeError unless every env runner of ``algo`` samples with the policy heads of
    the restored ``state`` (its learner group's modules, one per agent id)."""
    modules = state["learner_group"]["learner"]["rl_module"]
    key = "pi.net.mlp.0.weight"
    heads = algo.env_runner_group.foreach_env_runner(
        lambda runner: {a: runner.module[a].get_state()[key] for a in agents},
        local_env_runner=False)
    for index, head in enumerate(heads):
        for a in agents:
            if not np.array_equal(np.asarray(head[a]), modules[a][key]):
                raise RuntimeError(f"env runner {index + 1} did not take the restored "
                                   f"weights of {a}; the run cannot resume")
