"""The env an actor holds, built from the plain dict a run ships to every worker."""

from __future__ import annotations


def env_config_from_dict(data: dict):
    """The ``EnvConfig`` of a run's plain env dict: ``feedback``, ``disturbances`` (a
    ``DisturbanceConfig.to_dict()``), ``control_hz`` (Hz) and ``max_walk_time_s`` (s), and
    the controller's interface where it is not the paper's: ``obs_mode`` (default "paper")
    and ``action_mode`` (default "swing")."""
    from biped_marl.disturbances import DisturbanceConfig
    from biped_marl.env import EnvConfig

    return EnvConfig(feedback=data["feedback"],
                     disturbances=DisturbanceConfig.from_dict(data["disturbances"]),
                     control_hz=data["control_hz"], max_walk_time_s=data["max_walk_time_s"],
                     obs_mode=data.get("obs_mode", "paper"),
                     action_mode=data.get("action_mode", "swing"))
