"""A linear balance law on biped_walk_v1, the `biped-demo` walk as a script.

θ = −k1·obs0 − k2·obs1 for each agent (the calibration's best linear law, README). The walk
is ``biped_marl.workers.reporting.demo.walk_linear_law``, which uses the public PettingZoo API alone
(``parallel_env``, ``reset``, ``step``); read it there. This script prints the outcome and
writes nothing.
Run: ``python examples/linear_feedback.py --seconds 120 --seed 0``.
"""

import argparse

from biped_marl.workers.reporting.demo import walk_linear_law


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--k1", type=float, default=3.0)
    parser.add_argument("--k2", type=float, default=1.0)
    args = parser.parse_args(argv)
    rows, info = walk_linear_law(args.seconds, args.seed, args.k1, args.k2)
    print(f"walked {info['walk_time_s']:.1f} s, {info['distance_m']:.2f} m of "
          f"{info['planned_distance_m']:.2f} m planned; fell={info['fell']} "
          f"success={info['success']} ({len(rows)} control steps)")
    return info


if __name__ == "__main__":
    main()
