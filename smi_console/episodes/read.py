"""Read finished episodes back: the summary from ``meta.json`` alone, or every array.

Folders being written (``.episode-*``) and anything not named ``episode_NNNNNN`` are
skipped. A finished folder that cannot be read raises :class:`CorruptFileError` naming it.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smi_console.classes import N_CLASSES
from smi_console.errors import CorruptFileError, SchemaVersionError, StoreError
from smi_console.skin.frame import FRAME_SHAPE

from .format import ARRAYS, DATA_FILE, FORMAT, META_FILE, VERSION, EpisodeMeta, episode_dirs


@dataclass(frozen=True)
class EpisodeSummary:
    """An episode's ``meta.json``: what it is and how it ended, without its arrays.

    Attributes:
        path: the episode's folder.
        index: its number (the ``NNNNNN`` of the folder name).
        meta: what the episode is.
        success: whether the demonstration succeeded.
        info: the operator's outcome values (free names).
        frames: number of ticks.
        duration_s: ``frames / meta.fps`` (s).
        steps: the operator's step names, in the order they first occurred.
        has_probs: whether any tick carries class probabilities.
        created: when it was finished, seconds since the epoch.
    """

    path: Path
    index: int
    meta: EpisodeMeta
    success: bool
    info: dict[str, float | int | str | bool | None]
    frames: int
    duration_s: float
    steps: tuple[str, ...]
    has_probs: bool
    created: float


@dataclass(frozen=True, eq=False)
class Episode:
    """A finished episode with its arrays (``T`` ticks; read-only).

    Attributes:
        summary: the episode's ``meta.json``.
        t: ``(T,)`` simulated time (s).
        frames: ``(T, 2, 301)`` float32 skin frames (left, right).
        probs: ``(T, 2, 17)`` float32 class probabilities, zeros where ``probs_valid`` is
            False; ``None`` when no tick had any (the oracle).
        probs_valid: ``(T,)`` whether the tick had probabilities.
        commands: ``(T, 2, 8)`` commands per side.
        qpos: ``(T, n_joints)`` joint positions in ``meta.joint_names`` order.
        qvel: ``(T, n_joints)`` joint velocities.
        gripper: ``(T, 2)`` gripper openings (m).
        wheels: ``(T, 2)`` wheel speeds (rad/s).
        objects: ``(T, n_objects, 7)`` object poses, position (m) + wxyz quaternion.
        step: ``(T,)`` index into ``summary.steps`` per tick.
    """

    summary: EpisodeSummary
    t: np.ndarray
    frames: np.ndarray
    probs: np.ndarray | None
    probs_valid: np.ndarray
    commands: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    gripper: np.ndarray
    wheels: np.ndarray
    objects: np.ndarray
    step: np.ndarray

    @property
    def meta(self) -> EpisodeMeta:
        return self.summary.meta

    @property
    def n_frames(self) -> int:
        return len(self.t)

    @property
    def steps(self) -> tuple[str, ...]:
        """The step name of every tick."""
        names = self.summary.steps
        return tuple(names[i] for i in self.step)


def _bad(path: Path, what: str) -> CorruptFileError:
    return CorruptFileError(
        f"episode {path}: {what}; move the folder out of the episodes folder (or restore it "
        "from a backup) and try again"
    )


def read_summary(path: str | Path) -> EpisodeSummary:
    """The summary of the episode folder ``path`` (its ``meta.json``)."""
    path = Path(path)
    try:
        d: dict[str, Any] = json.loads((path / META_FILE).read_text())
    except FileNotFoundError:
        raise _bad(path, f"{META_FILE} is missing") from None
    except (OSError, ValueError) as exc:
        raise _bad(path, f"{META_FILE} cannot be read ({exc})") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise _bad(path, f"{META_FILE} is not an SMI episode")
    if not isinstance(d.get("version"), int) or d["version"] > VERSION:
        raise SchemaVersionError(
            f"episode {path} has format version {d.get('version')}, this code reads up to "
            f"{VERSION}: update smi-console"
        )
    name = path.name
    try:
        return EpisodeSummary(
            path=path,
            index=int(name.rsplit("_", 1)[-1]) if name.startswith("episode_") else -1,
            meta=EpisodeMeta.from_json(d["meta"]),
            success=bool(d["success"]),
            info=dict(d["info"]),
            frames=int(d["frames"]),
            duration_s=float(d["duration_s"]),
            steps=tuple(d["steps"]),
            has_probs=bool(d["has_probs"]),
            created=float(d["created"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise _bad(path, f"{META_FILE} lacks or garbles {exc}") from None


def read_episode(path: str | Path) -> Episode:
    """The episode in folder ``path``, every array checked against its ``meta.json``."""
    summary = read_summary(path)
    path = Path(path)
    meta, n = summary.meta, summary.frames
    want = {
        "t": (n,),
        "frames": (n, *FRAME_SHAPE),
        "probs": (n, 2, N_CLASSES),
        "probs_valid": (n,),
        "commands": (n, 2, None),  # the command width is the writer's to check
        "qpos": (n, len(meta.joint_names)),
        "qvel": (n, len(meta.joint_names)),
        "gripper": (n, 2),
        "wheels": (n, 2),
        "objects": (n, len(meta.object_names), 7),
        "step": (n,),
    }
    try:
        with np.load(path / DATA_FILE, allow_pickle=False) as z:
            arrays = {k: z[k] for k in ARRAYS}
    except FileNotFoundError:
        raise _bad(path, f"{DATA_FILE} is missing") from None
    except KeyError as exc:
        raise _bad(path, f"{DATA_FILE} lacks the array {exc}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise _bad(path, f"{DATA_FILE} is truncated or corrupt ({exc})") from None
    for k, a in arrays.items():
        shape = want[k]
        if a.ndim != len(shape) or any(w is not None and s != w for s, w in zip(a.shape, shape)):
            raise _bad(path, f"{DATA_FILE}: {k} has shape {a.shape}, its meta says {shape}")
        if a.dtype != np.dtype(ARRAYS[k]):
            raise _bad(path, f"{DATA_FILE}: {k} is {a.dtype}, expected {ARRAYS[k]}")
        a.setflags(write=False)
    if np.any(arrays["step"] < 0) or np.any(arrays["step"] >= len(summary.steps)):
        raise _bad(path, f"{DATA_FILE}: step indices outside the {len(summary.steps)} step names")
    probs = arrays.pop("probs") if arrays["probs_valid"].any() else None
    arrays.pop("probs", None)
    return Episode(summary=summary, probs=probs, **arrays)


def summaries(root: str | Path) -> list[EpisodeSummary]:
    """The summaries of the finished episodes under ``root``, in index order."""
    return [read_summary(p) for _, p in _dirs(root)]


def iter_episodes(root: str | Path) -> Iterator[Episode]:
    """The finished episodes under ``root``, in index order, one at a time."""
    for _, p in _dirs(root):
        yield read_episode(p)


def read_episodes(root: str | Path) -> list[Episode]:
    """Every finished episode under ``root``, in index order."""
    return list(iter_episodes(root))


def _dirs(root: str | Path) -> list[tuple[int, Path]]:
    root = Path(root)
    if not root.is_dir():
        raise StoreError(f"no episodes folder at {root}: give the folder the demos wrote to")
    return episode_dirs(root)
