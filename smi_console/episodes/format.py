"""The on-disk episode: what one folder holds, and the metadata every episode carries.

A finished episode is a folder ``episode_NNNNNN`` under the episodes root, holding
``data.npz`` (the per-tick arrays, :data:`ARRAYS`) and ``meta.json`` (:class:`EpisodeMeta`,
the outcome, the step names and the shapes). A folder appears under that name only when
both files are complete (written under a temporary name, fsynced, renamed), so a crash
never leaves a half episode that looks finished. docs/episodes.md describes the format.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from smi_console.data.meta import SUPPORTS, Support
from smi_console.errors import ConfigError, check_choice

FORMAT = "smi-episode"
VERSION = 1
DATA_FILE = "data.npz"
META_FILE = "meta.json"
FOLDER = "episode_{index:06d}"
FOLDER_RE = re.compile(r"episode_(\d{6,})")
TMP_PREFIX = ".episode-"  # a folder being written (never read back)

# name -> (dtype, per-tick shape as a format string over the meta's sizes)
ARRAYS: dict[str, str] = {
    "t": "float64",  # simulated time (s)
    "frames": "float32",  # (2, 301) skin frame, left and right patch
    "probs": "float32",  # (2, 17) class probabilities (zeros where probs_valid is False)
    "probs_valid": "bool",  # whether the tick had probabilities
    "commands": "float64",  # (2, 8) commands per side
    "qpos": "float64",  # (n_joints,) joint positions (rad or m)
    "qvel": "float64",  # (n_joints,) joint velocities (rad/s or m/s)
    "gripper": "float64",  # (2,) gripper openings (m)
    "wheels": "float64",  # (2,) wheel speeds (rad/s)
    "objects": "float64",  # (n_objects, 7) position (m) + wxyz quaternion
    "step": "int32",  # index into the meta's step names
}


@dataclass(frozen=True)
class EpisodeMeta:
    """What an episode is: the task, who performed it and how it was sensed.

    Attributes:
        task: the demonstration's name (``coffee``, ``box``, ``cart`` or any other).
        seed: the seed that reproduces the episode.
        operator: the operator profile that touched the patches.
        model: the classifier's name, ``None`` for the oracle (true labels).
        support: the patches' support, ``elastomer`` or ``pla``.
        fps: ticks per second (100.0, the skin's rate).
        joint_names: the joints whose positions and velocities each tick holds.
        object_names: the objects whose poses each tick holds.
    """

    task: str
    seed: int
    operator: str
    model: str | None
    support: Support
    fps: float
    joint_names: tuple[str, ...]
    object_names: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.task or not self.task.strip():
            raise ConfigError("EpisodeMeta.task is empty: name the demonstration, e.g. 'coffee'")
        check_choice("support", self.support, SUPPORTS)
        if not self.fps > 0:
            raise ConfigError(f"EpisodeMeta.fps must be > 0 ticks/s, got {self.fps}")
        for kind, names in (("joint_names", self.joint_names), ("object_names", self.object_names)):
            if not isinstance(names, tuple) or not all(isinstance(n, str) and n for n in names):
                raise ConfigError(f"EpisodeMeta.{kind} must be a tuple of non-empty names")
            if len(set(names)) != len(names):
                raise ConfigError(f"EpisodeMeta.{kind} has duplicates: {', '.join(names)}")

    def to_json(self) -> dict[str, Any]:
        """The meta as JSON-ready values."""
        d = asdict(self)
        d["joint_names"], d["object_names"] = list(self.joint_names), list(self.object_names)
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> EpisodeMeta:
        """The meta back from :meth:`to_json`'s values."""
        return cls(
            task=str(d["task"]),
            seed=int(d["seed"]),
            operator=str(d["operator"]),
            model=None if d["model"] is None else str(d["model"]),
            support=d["support"],
            fps=float(d["fps"]),
            joint_names=tuple(d["joint_names"]),
            object_names=tuple(d["object_names"]),
        )


def episode_dirs(root: Path) -> list[tuple[int, Path]]:
    """``(index, folder)`` of the finished episodes under ``root``, in index order
    (folders being written, and anything else, are left out)."""
    if not root.is_dir():
        return []
    found = []
    for p in root.iterdir():
        m = FOLDER_RE.fullmatch(p.name)
        if m and p.is_dir():
            found.append((int(m.group(1)), p))
    return sorted(found)
