"""Record one demonstration tick by tick, then store it as a finished episode at once.

:class:`EpisodeWriter` keeps the ticks in memory (about 3 KB a tick: 18 MB a minute at
100 Hz) and touches the disk only in :meth:`EpisodeWriter.finish`, which writes the folder
under a temporary name, fsyncs it and renames it into place. A writer that is discarded,
or a process killed before ``finish`` returns, leaves no finished episode behind.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from pathlib import Path

import numpy as np

from smi_console.classes import N_CLASSES
from smi_console.control.mapping import N_COMMANDS
from smi_console.data.schema import fsync
from smi_console.errors import ConfigError, InvalidFrameError, ShapeError, StateConflictError
from smi_console.skin.frame import FRAME_SHAPE

from .format import (
    DATA_FILE,
    FOLDER,
    FORMAT,
    META_FILE,
    TMP_PREFIX,
    VERSION,
    EpisodeMeta,
    episode_dirs,
)
from .read import Episode, iter_episodes, read_episode, read_episodes

# the whole recording API in one module (what the demo runner imports)
__all__ = [
    "Episode",
    "EpisodeMeta",
    "EpisodeWriter",
    "iter_episodes",
    "read_episode",
    "read_episodes",
]

Info = dict[str, float | int | str | bool | None]  # None: not applicable (JSON null)


def _checked(name: str, value: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    a = np.asarray(value)
    if a.shape != shape:
        raise ShapeError(
            f"EpisodeWriter.add: {name} has shape {a.shape}, expected {shape} ({what}); "
            "the tick was not recorded"
        )
    if not np.issubdtype(a.dtype, np.number) or not np.all(np.isfinite(a)):
        raise InvalidFrameError(
            f"EpisodeWriter.add: {name} holds NaN, inf or non-numbers ({what}); "
            "the tick was not recorded: check the source of this value"
        )
    return a


class EpisodeWriter:
    """Collects the ticks of one episode; :meth:`finish` stores them under ``root``.

    Args:
        root: the episodes folder (created on ``finish`` if needed).
        meta: what the episode is.

    The constructor touches no file; ``add`` checks each tick (shapes, finite values,
    rising time) and refuses a bad one with a one-line error, keeping the ticks before it.
    """

    def __init__(self, root: Path, meta: EpisodeMeta) -> None:
        if not isinstance(meta, EpisodeMeta):
            raise ConfigError(f"EpisodeWriter needs an EpisodeMeta, got {type(meta).__name__}")
        self.root = Path(root)
        self.meta = meta
        self._shapes = {
            "frames": (FRAME_SHAPE, "left and right skin frame"),
            "probs": ((2, N_CLASSES), "class probabilities per patch, or None"),
            "commands": ((2, N_COMMANDS), "commands per side"),
            "qpos": ((len(meta.joint_names),), "one position per joint of meta.joint_names"),
            "qvel": ((len(meta.joint_names),), "one velocity per joint of meta.joint_names"),
            "gripper": ((2,), "gripper openings (m), left and right"),
            "wheels": ((2,), "wheel speeds (rad/s), left and right"),
            "objects": ((len(meta.object_names), 7), "pos + wxyz quat per meta.object_names"),
        }
        self._ticks: dict[str, list[np.ndarray]] = {k: [] for k in (*self._shapes, "t")}
        self._valid: list[bool] = []
        self._steps: list[int] = []
        self._step_names: dict[str, int] = {}
        self._state = "open"  # open -> finished | discarded

    def __len__(self) -> int:
        return len(self._valid)

    def add(
        self,
        *,
        t: float,
        frames: np.ndarray,
        probs: np.ndarray | None,
        commands: np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        gripper: np.ndarray,
        wheels: np.ndarray,
        objects: np.ndarray,
        step: str,
    ) -> None:
        """Record one tick (arrays are copied). Raises :class:`ShapeError` or
        :class:`InvalidFrameError` and records nothing if any value is malformed."""
        self._require_open("add a tick to")
        if not isinstance(t, int | float | np.number) or not math.isfinite(t):
            raise InvalidFrameError(f"EpisodeWriter.add: t must be a finite time (s), got {t!r}")
        if self._ticks["t"] and not t > self._ticks["t"][-1]:
            raise InvalidFrameError(
                f"EpisodeWriter.add: t={t} does not follow the last tick's t={self._ticks['t'][-1]}:"
                " ticks must be added in rising time"
            )
        if not isinstance(step, str) or not step:
            raise ConfigError(f"EpisodeWriter.add: step must be a non-empty name, got {step!r}")
        given = {
            "frames": frames,
            "probs": probs,
            "commands": commands,
            "qpos": qpos,
            "qvel": qvel,
            "gripper": gripper,
            "wheels": wheels,
            "objects": objects,
        }
        arrays = {
            k: _checked(k, v, *self._shapes[k])
            for k, v in given.items()
            if not (k == "probs" and v is None)
        }
        arrays.setdefault("probs", np.zeros(self._shapes["probs"][0]))
        for k, a in arrays.items():
            self._ticks[k].append(
                np.array(a, np.float32 if k in ("frames", "probs") else np.float64)
            )
        self._ticks["t"].append(float(t))
        self._valid.append(probs is not None)
        self._steps.append(self._step_names.setdefault(step, len(self._step_names)))

    def finish(self, *, success: bool, info: Info) -> Path:
        """Store the episode as the next ``episode_NNNNNN`` folder under ``root`` and
        return it. Atomic: the folder appears complete or not at all."""
        self._require_open("finish")
        if not self._valid:
            raise StateConflictError("EpisodeWriter.finish: no tick was added; discard() it")
        info = _checked_info(info)
        data = {k: np.stack(v) for k, v in self._ticks.items() if k != "t"}
        data["t"] = np.asarray(self._ticks["t"], np.float64)
        data["probs_valid"] = np.asarray(self._valid, bool)
        data["step"] = np.asarray(self._steps, np.int32)
        self.root.mkdir(parents=True, exist_ok=True)
        tmp = self.root / f"{TMP_PREFIX}{os.getpid()}-{time.monotonic_ns()}"
        tmp.mkdir()
        try:
            np.savez_compressed(tmp / DATA_FILE, **data)
            meta = {
                "format": FORMAT,
                "version": VERSION,
                "meta": self.meta.to_json(),
                "success": bool(success),
                "info": info,
                "frames": len(self._valid),
                "duration_s": len(self._valid) / self.meta.fps,
                "t0": data["t"][0],
                "steps": list(self._step_names),
                "has_probs": bool(data["probs_valid"].any()),
                "shapes": {k: list(v.shape) for k, v in data.items()},
                "created": time.time(),
            }
            (tmp / META_FILE).write_text(json.dumps(meta, indent=1))
            for f in (DATA_FILE, META_FILE):
                fsync(tmp / f)
            fsync(tmp)
            out = self._rename(tmp)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        fsync(self.root)
        self._state = "finished"
        self._ticks = {}
        return out

    def discard(self) -> None:
        """Drop the ticks; nothing is stored (calling it again, or after ``finish``, is a
        no-op for a discarded writer and an error for a finished one)."""
        if self._state == "finished":
            raise StateConflictError("EpisodeWriter.discard: the episode is already finished")
        self._state = "discarded"
        self._ticks, self._valid, self._steps = {}, [], []

    def _rename(self, tmp: Path) -> Path:
        """Rename ``tmp`` to the next free index (another writer may take one first)."""
        found = episode_dirs(self.root)
        index = found[-1][0] + 1 if found else 0
        for _ in range(1000):
            out = self.root / FOLDER.format(index=index)
            try:
                os.rename(tmp, out)  # fails on an existing (non-empty) episode folder
                return out
            except OSError:
                if not out.exists():
                    raise
                index += 1
        raise StateConflictError(f"no free episode number under {self.root}")  # pragma: no cover

    def _require_open(self, what: str) -> None:
        if self._state != "open":
            raise StateConflictError(
                f"EpisodeWriter: cannot {what} an episode that is {self._state}; "
                "start a new EpisodeWriter"
            )


def _checked_info(info: Info) -> Info:
    if not isinstance(info, dict):
        raise ConfigError(f"EpisodeWriter.finish: info must be a dict, got {type(info).__name__}")
    for k, v in info.items():
        if not isinstance(k, str) or not (v is None or isinstance(v, bool | int | float | str)):
            raise ConfigError(
                f"EpisodeWriter.finish: info[{k!r}] = {v!r}: keys must be names and values "
                "float, int, str, bool or None"
            )
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"EpisodeWriter.finish: info[{k!r}] = {v} is not finite")
    return dict(info)
