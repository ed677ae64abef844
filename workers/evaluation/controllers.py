"""Controllers by name: the references, any linear law, a run folder's champion or a policy file.

One home for turning what a user types (``expert``, ``linear``, ``linear:3,0.5``, a run folder,
a ``policy.json``) into a policy dict that the rollouts walk: ``{"actor_kind", "agents":
{agent: {"genome"}}, "critics", "env"}``. Walks do not depend on the critic, so the
references carry Table 4's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from biped_marl.agents.agent_types import get_agent_type, initial_critic
from biped_marl.agents.asn import expert_genome
from biped_marl.agents.linear_law import REFERENCE_GAINS

from biped_marl.env import AGENTS

INTERFACE_KEYS = ("obs_mode", "action_mode")
"""Env keys of a controller's interface, not of the task: a policy file keeps them when it
meets another task, and the references walk without them (the paper's observation and the
swing action)."""
REFERENCES = ("expert", "linear")
"""The reference controllers: Table 3 untrained, and θ = −(3·x1 + 1·x2)."""


def reference_critic() -> dict:
    """Table 4's fuzzy critic (crisp scale), carried by policies whose critic is never used."""
    return initial_critic(get_agent_type("gafrl-b"), np.random.default_rng(0)).to_dict()


def policy_of(actor_kind: str, genomes: dict, env_config: dict) -> dict:
    """A policy dict from per-agent genomes."""
    critic = reference_critic()
    return {"actor_kind": actor_kind,
            "agents": {a: {"genome": np.asarray(genomes[a], dtype=float)} for a in AGENTS},
            "critics": {a: critic for a in AGENTS}, "env": env_config}


def expert_policy(env_config: dict) -> dict:
    """Table 3's fuzzy law with its initial MFs, on both agents."""
    return policy_of("fuzzy", dict.fromkeys(AGENTS, expert_genome()), env_config)


def linear_policy(env_config: dict, gains: tuple[float, float] = REFERENCE_GAINS) -> dict:
    """θ = −(k1·x1 + k2·x2) on both agents (degrees per normalised unit)."""
    return policy_of("linear", dict.fromkeys(AGENTS, np.array(gains, dtype=float)),
                     env_config)


def reference_policy(name: str, env_config: dict) -> dict:
    """A reference controller as a policy dict (both agents alike)."""
    if name == "expert":
        return expert_policy(env_config)
    if name == "linear":
        return linear_policy(env_config)
    raise ValueError(f"unknown reference {name!r}; expected one of {list(REFERENCES)}")


def controller_policy(spec: str, env_config: dict) -> tuple[str, dict]:
    """(label, policy) for ``spec``: ``expert``, ``linear``, ``linear:K1,K2``, a run folder
    holding a policy.json, or a policy.json file. A file's own env is replaced by
    ``env_config``, so that every controller meets the same task, except for its interface
    (``INTERFACE_KEYS``: what it observes and how it acts). ValueError naming the
    spec and what was expected otherwise."""
    if spec in REFERENCES:
        return spec, reference_policy(spec, env_config)
    if spec.startswith("linear:"):
        try:
            k1, k2 = (float(v) for v in spec[len("linear:"):].split(","))
        except ValueError:
            raise ValueError(f"controller {spec!r}: expected linear:K1,K2 with two numbers "
                             f"(degrees per normalised unit)") from None
        return spec, linear_policy(env_config, (k1, k2))
    path = Path(spec)
    file = path / "policy.json" if path.is_dir() else path
    if not file.is_file():
        raise ValueError(f"controller {spec!r}: expected 'expert', 'linear', 'linear:K1,K2', "
                         f"a run folder with a policy.json or a policy.json file")
    policy = dict(load_policy(file))
    interface = {k: policy["env"][k] for k in INTERFACE_KEYS if k in policy["env"]}
    policy["env"] = {**env_config, **interface}
    label = path.name if path.is_dir() else f"{path.parent.name}/{path.name}"
    return label, policy


def load_policy(path: Path) -> dict:
    """Read and check a policy.json; ValueError naming the file and the problem."""
    from biped_marl.agents.agent_types import actor_from_genome
    from biped_marl.agents.critics import critic_from_dict

    from biped_marl.workers.evaluation import artifacts
    from biped_marl.workers.pool.envs import env_config_from_dict

    try:
        policy = artifacts.read_policy(path)
        for key in ("actor_kind", "agents", "critics", "env"):
            if key not in policy:
                raise ValueError(f"missing key {key!r}")
        for agent in AGENTS:
            genome = np.asarray(policy["agents"][agent]["genome"])
            if genome.dtype.kind not in "iuf":
                raise ValueError(f"{agent} genome must be numbers, got dtype {genome.dtype}")
            actor_from_genome(policy["actor_kind"], genome.astype(float))
            critic_from_dict(policy["critics"][agent])
        env_config_from_dict(policy["env"])
    except (ValueError, KeyError, TypeError, AttributeError, UnicodeDecodeError) as exc:
        reason = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise ValueError(f"{path} is not a valid policy: {reason}") from None
    return policy


def by_interface(controllers: list[tuple[str, dict]]) -> list[tuple[dict, list]]:
    """``(label, policy)`` pairs grouped by their env, in first-seen order: a pool walks
    one env, so controllers of another interface (``INTERFACE_KEYS``) need their own."""
    groups: list[tuple[dict, list]] = []
    for label, policy in controllers:
        for env, members in groups:
            if env == policy["env"]:
                members.append((label, policy))
                break
        else:
            groups.append((policy["env"], [(label, policy)]))
    return groups
