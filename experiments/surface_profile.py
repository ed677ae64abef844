"""A champion's control surface along the error axis: how much it commands for small errors.

For each controller (a run folder's champion, ``linear`` for the law (3, 1), ``expert``, or
any other name ``workers.evaluation.controllers`` knows), prints per
agent the command θ(e, 0) − θ(0, 0) in degrees at the normalised ZMP errors ``--errors``
(rate zero) and the secant gain −(θ(e, 0) − θ(0, 0)) / e in degrees per normalised unit, so
a flat centre (a dead band: little command for small errors, more further out) shows as a
secant gain that grows with e. The sign is the law's: θ = −(k1·Δzmp + k2·Δżmp), so a
positive gain corrects.

    python experiments/surface_profile.py linear results/balance/tracking-garl-seed1 \
        results/balance/tracking-gafrl-c-seed{0,1,2}
"""

from __future__ import annotations

import argparse
from pathlib import Path

from biped_marl.agents.agent_types import actor_from_genome
from biped_marl.workers.evaluation.controllers import controller_policy

ERRORS = (0.05, 0.1, 0.25, 0.5, 1.0)
"""Normalised ZMP errors Δzmp at which the surface is read (rate Δżmp = 0)."""


def actors(source: str) -> dict:
    """Per agent, a callable (Δzmp, Δżmp) -> θ in degrees of the controller ``source``
    names (``workers.evaluation.controllers.controller_policy``: expert, linear, linear:K1,K2, a run
    folder or a policy.json). SystemExit naming the source when it names none."""
    try:
        _, policy = controller_policy(source, env_config=None)  # read, never walked
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    return {agent: actor_from_genome(policy["actor_kind"], spec["genome"]).act
            for agent, spec in policy["agents"].items()}


def secant_gains(act, errors=ERRORS) -> list[float]:
    """−(θ(e, 0) − θ(0, 0)) / e (degrees per normalised unit) at each error e."""
    zero = act(0.0, 0.0)
    return [-(act(e, 0.0) - zero) / e for e in errors]


def main(argv: list[str] | None = None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sources", nargs="+",
                   help="controllers: run folders, 'linear' (the law (3, 1)), 'expert', ...")
    p.add_argument("--errors", type=float, nargs="+", default=list(ERRORS),
                   help="normalised errors at which to read the surface (each > 0)")
    ns = p.parse_args(argv)
    if any(not e > 0 for e in ns.errors):
        p.error(f"--errors must all be > 0, got {ns.errors}")
    rows = []
    print("secant gain −(θ(e, 0) − θ(0, 0)) / e in °/unit at e = "
          + " ".join(f"{e:g}" for e in ns.errors))
    for source in ns.sources:
        for agent, act in actors(source).items():
            gains = secant_gains(act, ns.errors)
            rows.append({"source": Path(source).name, "agent": agent, "gains": gains})
            print(f"{Path(source).name:>26} {agent}  " + " ".join(f"{g:6.2f}" for g in gains))
    return rows


if __name__ == "__main__":
    main()
