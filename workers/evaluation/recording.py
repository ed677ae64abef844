"""A walk as pictures: the frames of a policy's walk and their GIF (``gafrl-eval --record``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from biped_marl.env import AGENTS

from biped_marl.agents.agent_types import actor_from_genome


def walk_frames(env, policy: dict, seed: int, max_time_s: float, every: int = 4) -> list:
    """RGB frames of ``policy`` (a policy.json dict) walking ``env`` (made with
    ``render_mode="rgb_array"``) from ``reset(seed)`` for at most ``max_time_s`` (s): the
    first frame and one every ``every`` control steps. Each actor maps its agent's whole
    observation to the env action, as in ``rollouts.rollout``."""
    kinds = policy["actor_kind"]
    kinds = kinds if isinstance(kinds, dict) else dict.fromkeys(AGENTS, kinds)
    actors = {a: actor_from_genome(kinds[a], policy["agents"][a]["genome"]) for a in AGENTS}
    obs, _ = env.reset(seed=int(seed))
    frames, k = [env.render()], 0
    while env.agents and k < max_time_s * env.config.control_hz:
        obs, *_ = env.step({a: actors[a].action(obs[a]) for a in AGENTS})
        k += 1
        if k % every == 0:
            frames.append(env.render())
    return frames


def write_gif(frames: list, path: Path, fps: int) -> None:
    """Write ``frames`` (H×W×3 uint8 arrays) to ``path`` as a looping GIF at ``fps``."""
    from PIL import Image

    images = [Image.fromarray(np.asarray(f)) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps),
                   loop=0)
