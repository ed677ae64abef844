"""A run folder holds one run, and only its own.

- **One owner.** An exclusive ``fcntl.flock`` on ``.lock`` (which names the owner's host and
  PID) is held for the whole run; a second run on the folder is refused and told the owner.
  The owner removes ``.lock`` when it lets go, and a refused run removes what it made.
- **No silent mixing.** A fresh run in a folder that already holds a run is refused unless
  ``overwrite``, which first removes the old run's files; ``resume`` needs a checkpoint, and
  refuses one whose config differs from the run's.
- **Data, not code.** The checkpoint is one JSON file (arrays as typed lists, floats written
  exactly); nothing on load can execute code. An old ``checkpoint.pkl`` is never loaded.
- **Atomic writes.** Every output is written to a unique temporary name, fsynced, then renamed.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
from pathlib import Path

import numpy as np

from biped_marl.workers.evaluation.artifacts import atomic_write

CHECKPOINT = "checkpoint.json"
LOCK = ".lock"
RUN_FILES = ("config.json", CHECKPOINT, "checkpoint.pkl", "generations.csv", "timings.csv",
             "zmp_last.csv", "zmp_first_success.csv", "export_initial.npz",
             "export_final.npz", "policy.json", "held_out.csv", "held_out_summary.csv",
             "summary.json", "held_out_timing.json", "curve.csv")
"""Files a run writes; ``overwrite`` removes exactly these (and cached reference walks)."""
HELD_OUT_TIMING = "held_out_timing.json"
"""Wall seconds of a run's final held-out and reference walks (the generations' are in
timings.csv); information, not a result."""






def changed_fields(saved: dict, result_affecting: dict) -> list[str]:
    """Sorted names of the fields in which a saved config differs from ``result_affecting``
    (a field one of them lacks counts as a difference); both are read as what they compute
    with (``records.resolved_fields``), so a record of an older version compares too."""
    from biped_marl.workers.training.records import RecordError, resolved_fields

    try:
        saved = json.loads(json.dumps(resolved_fields(saved)))
    except (RecordError, TypeError) as exc:
        return [f"the record ({exc})"]
    wanted = json.loads(json.dumps(result_affecting))
    return sorted(k for k in set(saved) | set(wanted) if saved.get(k) != wanted.get(k))


class RunFolderError(ValueError):
    """A run folder cannot be used as asked (the CLIs exit 2 with its message)."""


# ------------------------------------------------------------------ checkpoint encoding
def to_data(value):
    """Plain JSON data from nested dicts, lists, numpy arrays and scalars."""
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.tolist(), "dtype": value.dtype.str, "shape": value.shape}
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("checkpoint dict keys must be strings")
        return {k: to_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_data(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"cannot store {type(value).__name__} in a checkpoint")


def from_data(value):
    """Inverse of :func:`to_data`."""
    if isinstance(value, dict):
        if "__ndarray__" in value:
            dtype = np.dtype(value["dtype"])
            if dtype.kind not in "biuf":
                raise ValueError(f"checkpoint array has a non-numeric dtype {dtype}")
            return np.array(value["__ndarray__"], dtype=dtype).reshape(value["shape"])
        return {k: from_data(v) for k, v in value.items()}
    if isinstance(value, list):
        return [from_data(v) for v in value]
    return value


class RunFolder:
    """The output folder of one run, locked for as long as the run holds it."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock_handle = None

    # ------------------------------------------------------------------ checks
    @staticmethod
    def check_path(path: str | Path) -> None:
        """RunFolderError unless ``path`` is, or can become, a folder."""
        p = Path(path)
        for parent in [p, *p.parents]:
            if parent.exists() and not parent.is_dir():
                what = "names a file" if parent == p else f"lies under the file {parent}"
                raise RunFolderError(f"--out {str(p)!r} {what}; expected a folder")

    def holds_a_run(self) -> bool:
        """Whether the folder already holds a run's files."""
        return any((self.path / name).exists() for name in RUN_FILES)

    def open(self, result_affecting: dict, resume: bool, overwrite: bool) -> dict | None:
        """Lock the folder and check it; return the checkpoint's state on resume.

        Raises RunFolderError (nothing written) when another run holds the folder, when a
        fresh run meets an old one without ``overwrite``, when ``resume`` finds a pickle, a
        corrupt file, or a checkpoint of another config, or no run at all (a mistyped --out).
        ``resume`` continues whatever run is there: one stopped before its first checkpoint
        (its config.json, nothing computed yet) starts from the start.
        """
        self.check_path(self.path)
        made = [p for p in [self.path, *self.path.parents] if not p.exists()]
        self.path.mkdir(parents=True, exist_ok=True)
        left_behind = (self.path / LOCK).exists()  # a run stopped here without its exit
        try:
            self._lock()
            if resume and self._nothing_computed_yet(result_affecting, left_behind):
                self._clear()
                return None
            if resume:
                return self._load(result_affecting)
            if self.holds_a_run():
                if not overwrite:
                    raise RunFolderError(
                        f"--out {str(self.path)!r} already holds a run; use --resume to "
                        f"continue it, --overwrite to replace it, or another --out")
                self._clear()
            return None
        except BaseException:
            self.close()
            for folder in made:  # innermost first; only the folders this call made
                if folder.exists() and not any(folder.iterdir()):
                    folder.rmdir()
            raise

    def _clear(self) -> None:
        """Remove a run's files (``RUN_FILES``) and its cached reference walks."""
        for name in RUN_FILES:
            (self.path / name).unlink(missing_ok=True)
        for cached in self.path.glob("reference_*.csv"):
            cached.unlink()

    def _nothing_computed_yet(self, result_affecting: dict, left_behind: bool) -> bool:
        """Whether a --resume finds a run's config.json and no checkpoint, or no run file
        but the ``.lock`` of a run that stopped without its exit (``left_behind``): what a
        run leaves before its first checkpoint, so it starts from the start. RunFolderError
        when that config.json is another run's, or when a finished run's summary is there
        without its checkpoint."""
        if (self.path / CHECKPOINT).exists() or (self.path / "checkpoint.pkl").exists():
            return False
        if (self.path / "summary.json").exists():
            raise RunFolderError(f"--resume: {str(self.path)!r} holds a finished run "
                                 f"(summary.json) and no {CHECKPOINT}: nothing to continue; "
                                 f"read it as it is, or use --overwrite or another --out")
        if not (self.path / "config.json").exists():
            return left_behind and not self.holds_a_run()
        changed = self.finished_config_differs(result_affecting)
        if changed:
            raise RunFolderError(f"--resume refused: {self.path / 'config.json'} is of "
                                 f"another config (it differs in {changed}); use the same "
                                 f"options, --overwrite or another --out")
        return True

    def _lock(self) -> None:
        path = self.path / LOCK
        while True:
            handle = open(path, "a+")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.seek(0)
                owner = handle.read().strip() or "another process"
                handle.close()
                raise RunFolderError(f"--out {str(self.path)!r} is in use by {owner}; wait "
                                     f"for it or use another --out") from None
            # an owner that let go in the meantime removed the file this handle locks:
            # that lock guards nothing, so lock the file now at the path instead
            try:
                if os.stat(path).st_ino == os.fstat(handle.fileno()).st_ino:
                    break
            except FileNotFoundError:
                pass
            handle.close()
        handle.seek(0)
        handle.truncate()
        handle.write(f"host {socket.gethostname()} pid {os.getpid()}\n")
        handle.flush()
        self._lock_handle = handle

    def close(self) -> None:
        """Remove ``.lock`` and release the lock (in that order, so that no second owner
        can hold the file being removed)."""
        if self._lock_handle is not None:
            (self.path / LOCK).unlink(missing_ok=True)
            fcntl.flock(self._lock_handle, fcntl.LOCK_UN)
            self._lock_handle.close()
            self._lock_handle = None

    # ------------------------------------------------------------------ checkpoint
    def _load(self, result_affecting: dict) -> dict:
        path = self.path / CHECKPOINT
        if not path.exists():
            if (self.path / "checkpoint.pkl").exists():
                raise RunFolderError(
                    f"{self.path / 'checkpoint.pkl'} is a pickle from an older version; "
                    f"pickles are never loaded (loading one can run code). Start again with "
                    f"--overwrite")
            raise RunFolderError(f"--resume: {str(self.path)!r} holds no {CHECKPOINT}; "
                                 f"start without --resume")
        try:
            payload = json.loads(path.read_text())
            saved_config, state = payload["config"], from_data(payload["state"])
            if not isinstance(state, dict):
                raise ValueError("no state")
        except (ValueError, KeyError, TypeError, UnicodeDecodeError) as exc:
            raise RunFolderError(f"--resume: {path} is corrupt or truncated ({exc}); start "
                                 f"again with --overwrite") from None
        changed = changed_fields(saved_config, result_affecting)
        if changed:
            raise RunFolderError(f"--resume refused: the config differs from the stopped run "
                                 f"in {changed}; use the same options or a new --out")
        record = self.path / "config.json"
        from biped_marl.workers.training.records import resolved_fields

        edited = (self.finished_config_differs(resolved_fields(saved_config))
                  if record.exists() else [])
        if edited:
            raise RunFolderError(f"--resume refused: {record} differs from {path} in {edited} "
                                 f"(edited by hand?); restore it to the run's config, which "
                                 f"{CHECKPOINT} holds, or use --overwrite or another --out")
        return state

    def finished_config_differs(self, result_affecting: dict) -> list[str]:
        """The result-affecting fields in which the finished run of this folder (its
        config.json) differs from ``result_affecting``; [] when it is the same run."""
        try:
            saved = json.loads((self.path / "config.json").read_text())["config"]
        except (OSError, ValueError, KeyError, TypeError):
            return ["config.json (missing or unreadable)"]
        return changed_fields(saved, result_affecting)

    def save_checkpoint(self, result_affecting: dict, state: dict) -> None:
        """Atomically write the checkpoint, with the config it belongs to."""
        payload = {"format": 1, "config": result_affecting, "state": to_data(state)}
        atomic_write(self.path / CHECKPOINT, json.dumps(payload))


def recorded_path(folder: str | Path, recorded: str) -> Path:
    """A folder a run's config.json names (recorded relative to where the run started): as
    it stands if absolute, else under the first ancestor of the run ``folder`` (the folder
    itself first) that holds it, else as recorded (from the working directory)."""
    path = Path(recorded)
    if path.is_absolute():
        return path
    folder = Path(folder).resolve()
    for base in (folder, *folder.parents):
        if (base / path).exists():
            return base / path
    return path


def load_run(path: str | Path, need_state: bool = False) -> tuple:
    """A run folder for readers: ``(TrainConfig, state)``, the config rebuilt from
    config.json and the checkpoint's state (None without a checkpoint, or RunFolderError
    naming the folder when ``need_state``). RunFolderError when config.json is missing or
    cannot be read as a recipe (``records.config_from_record``)."""
    from biped_marl.workers.training.records import config_from_record

    folder = Path(path)
    try:
        record = json.loads((folder / "config.json").read_text())["config"]
    except (OSError, ValueError, KeyError) as exc:
        raise RunFolderError(f"{folder} is not a run folder (config.json: {exc})") from None
    try:
        config = config_from_record(record)
    except (ValueError, TypeError) as exc:
        raise RunFolderError(f"{folder}/config.json: {exc}") from None
    state = None
    if (folder / CHECKPOINT).exists():
        state = from_data(json.loads((folder / CHECKPOINT).read_text())["state"])
    elif need_state:
        raise RunFolderError(f"{folder} has no {CHECKPOINT} (finished runs in results/ keep "
                             f"none; the history has them)")
    return config, state
