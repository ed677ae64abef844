"""A linear balance law on biped_walk_v1, through the public PettingZoo API alone.

θ = −k1·obs0 − k2·obs1 for each agent (the calibration's best linear law, README).
Run: ``python examples/linear_feedback.py --seconds 120 --seed 0``.
"""

import argparse

import numpy as np

from biped_marl import biped_walk_v1


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--k1", type=float, default=3.0)
    parser.add_argument("--k2", type=float, default=1.0)
    args = parser.parse_args(argv)
    env = biped_walk_v1.parallel_env(max_walk_time_s=args.seconds)
    observations, infos = env.reset(seed=args.seed)
    while env.agents:
        actions = {agent: np.array([-args.k1 * obs[0] - args.k2 * obs[1]], dtype=np.float32)
                   for agent, obs in observations.items()}
        observations, rewards, terminations, truncations, infos = env.step(actions)
    env.close()
    info = infos["agent_x"]
    print(f"walked {info['walk_time_s']:.1f} s, {info['distance_m']:.2f} m of "
          f"{info['planned_distance_m']:.2f} m planned; fell={info['fell']} "
          f"success={info['success']}")
    return info


if __name__ == "__main__":
    main()
