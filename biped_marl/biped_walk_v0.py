"""biped_walk_v0 is now biped_walk_v1 (see its version history); this name stays an alias."""

from .biped_walk_v1 import BipedWalkAEC, env, parallel_env, raw_env  # noqa: F401
