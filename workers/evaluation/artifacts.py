"""What a run writes to its output directory: JSON, CSV (pandas) and NPZ, each atomically."""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import io
from importlib import metadata
from pathlib import Path

import numpy as np


GENERATION_COLUMNS = [
    "generation", "best_fitness_x", "best_fitness_y", "mean_fitness_x", "mean_fitness_y",
    "champion_walk_time_s", "champion_distance_m", "champion_planned_distance_m",
    "champion_fell", "sim_seconds_total", "episodes_total", "champion_successes", "success"]
"""Columns of generations.csv (one row per iteration); timings go to timings.csv."""
PACKAGES = ("numpy", "pybullet", "pettingzoo", "gymnasium", "ray", "pandas", "matplotlib")


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write ``data`` to ``path`` through a unique temporary file, fsync, then rename."""
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_savez(path: Path, arrays: dict) -> None:
    """``np.savez`` through :func:`atomic_write`."""
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write(path, buffer.getvalue())


def git_commit() -> str | None:
    """The project's git commit, if the code runs from a checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent,
                             capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


WALK_SOURCES = {"biped_marl": "*.py",
                "biped_marl.agents": ("asn.py", "linear_law.py", "paper.py", "policy.py"),
                "biped_marl.workers.evaluation": ("rollouts.py", "quality.py")}
"""The sources that shape a reference walk and its row (package -> file pattern or names):
the whole env, the two references' actors (Table 3's fuzzy network and the linear law), the
rollout and its quality meter. The learners (GA, CMA-ES, critics, SAM, the other actors)
shape training, not a reference's walk: the golden runs guard them."""


def code_fingerprint() -> str:
    """A hash of the sources that shape a reference walk (``WALK_SOURCES``) and of the URDF:
    equal fingerprints walk the references alike, so their cached walks stand."""
    import hashlib
    import importlib

    from biped_marl.robot import urdf_path

    files = []
    for package, names in WALK_SOURCES.items():
        folder = Path(importlib.import_module(package).__file__).parent
        paths = sorted(folder.glob(names)) if isinstance(names, str) else \
            [folder / n for n in names]
        files += [(f"{package}/{p.name}", p) for p in paths]
    files.append((Path(urdf_path()).name, Path(urdf_path())))
    digest = hashlib.sha256()
    for name, path in files:
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def package_versions() -> dict:
    """Installed versions of the packages the results depend on."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


PATH_FIELDS = ("out", "reference_cache")
"""Config fields that name folders: config.json records them relative (``portable_path``)."""


def portable_path(value):
    """A path as config.json records it: relative to the working directory the run was
    started from (from the repository root, a repository path), never absolute, so that no
    machine's folders are written into a run folder. Other values pass unchanged."""
    if isinstance(value, str) and os.path.isabs(value):
        return os.path.relpath(value)
    return value


def write_config(out: Path, config_dict: dict, worker_platforms: list | None = None,
                 command: list[str] | None = None) -> None:
    """config.json: the full config, package versions, git commit and platform.

    The platform (CPU model, numpy SIMD level of the driver and of each distinct worker) is
    information only: a resume on another CPU reads ``config`` alone.
    """
    from biped_marl.workers.pool.platform_info import platform_info

    config_dict = {k: portable_path(v) if k in PATH_FIELDS else v
                   for k, v in config_dict.items()}
    payload = {"config": config_dict,
               "command": " ".join(portable_path(a) for a in command or []),
               "versions": package_versions(), "git_commit": git_commit(),
               "platform": {"driver": platform_info(), "workers": worker_platforms or []}}
    atomic_write(out / "config.json", json.dumps(payload, indent=2, sort_keys=True))


TRACE_DIGITS = 6
"""Significant digits of a ZMP trace (µm at the foot's scale), what its figures need."""


def write_table(path: Path, rows: list[dict], columns: list[str] | None = None,
                digits: int = 10) -> None:
    """A CSV through pandas, with fixed float formatting so that runs compare byte for byte."""
    import pandas as pd

    frame = pd.DataFrame(rows, columns=columns)
    atomic_write(path, frame.to_csv(index=False, float_format=f"%.{digits}g"))


def write_trace(path: Path, trace: dict | None, digits: int = TRACE_DIGITS) -> None:
    """A champion walk's per-step ZMP trace, at ``digits`` significant digits (the full 17
    when asked: ``gafrl-train --trace-digits 17``)."""
    if trace:
        write_table(path, [dict(zip(trace, values)) for values in zip(*trace.values())],
                    list(trace), digits)


def write_exports(path: Path, exports: dict) -> None:
    """Named arrays of both agents' actor and critic ``export()``, flattened into one NPZ."""
    flat = {}
    for agent, parts in exports.items():
        for part, arrays in parts.items():
            for name, value in arrays.items():
                flat[f"{agent}/{part}/{name}"] = np.asarray(value)
    atomic_savez(path, flat)


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def write_policy(path: Path, policy: dict) -> None:
    """policy.json: both agents' actors and critics as plain lists, plus the env config."""
    atomic_write(path, json.dumps(_plain(policy), indent=2))


def read_policy(path: Path) -> dict:
    """Inverse of :func:`write_policy` (arrays come back as numpy arrays)."""
    data = json.loads(path.read_text())

    def arrays(d):
        return {k: (np.asarray(v) if isinstance(v, list) else arrays(v) if isinstance(v, dict)
                    else v) for k, v in d.items()}
    env = data.pop("env")  # the env config stays plain JSON
    out = arrays(data)
    out["env"] = env
    return out


def write_replay(out: Path, run: Path, policy: dict, rows: list[dict], what: str) -> None:
    """A new folder of a policy derived from ``run`` and replayed on its held-out seeds, as
    ``experiments/paired_quality.py`` reads one beside the run: the run's config.json (its
    seeds and task), the policy's policy.json, its walks' held_out.csv and replay.json
    (:func:`write_replay_note`). FileExistsError when ``out`` exists."""
    import shutil

    out = Path(out)
    out.mkdir(parents=True)
    shutil.copy(Path(run) / "config.json", out / "config.json")
    write_policy(out / "policy.json", policy)
    write_table(out / "held_out.csv", [{k: v for k, v in r.items() if k != "trace"}
                                       for r in rows])
    write_replay_note(out, run, what)


def write_replay_note(out: Path, run: Path, what: str) -> None:
    """replay.json: which run's folder a replay folder's config.json comes from (its name)
    and what policy was replayed on its held-out seeds, since the config is the run's."""
    note = {"run": Path(run).name, "replayed": what}
    atomic_write(Path(out) / "replay.json", json.dumps(note, indent=2) + "\n")
