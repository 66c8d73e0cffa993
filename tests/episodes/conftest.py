"""Episodes made with the real writer from realistic shapes (random but finite values)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from smi_console.episodes import EpisodeMeta, EpisodeWriter

JOINTS = tuple(f"{s}_joint{i}" for s in ("left", "right") for i in range(1, 7))
OBJECTS = ("cup", "box")
# (task, frames, classifier): the oracle (None) gives no probabilities
EPISODES = (("coffee", 150, "default"), ("box", 90, "default"), ("cart", 200, "default"))


def meta(task: str = "coffee", seed: int = 0, model: str | None = "default") -> EpisodeMeta:
    return EpisodeMeta(
        task=task,
        seed=seed,
        operator="default",
        model=model,
        support="elastomer",
        fps=100.0,
        joint_names=JOINTS,
        object_names=OBJECTS,
    )


def tick(rng: np.random.Generator, i: int, *, probs: bool = True) -> dict:
    """One tick's keyword arguments to ``EpisodeWriter.add``."""
    return {
        "t": 0.01 * (i + 1),
        "frames": rng.random((2, 301), dtype=np.float32),
        "probs": rng.dirichlet(np.ones(17), 2) if probs else None,
        "commands": rng.normal(0, 0.05, (2, 8)),
        "qpos": rng.normal(0, 1, len(JOINTS)),
        "qvel": rng.normal(0, 0.5, len(JOINTS)),
        "gripper": rng.uniform(0, 0.04, 2),
        "wheels": rng.normal(0, 2, 2),
        "objects": np.hstack([rng.normal(0, 1, (2, 3)), np.tile([1.0, 0, 0, 0], (2, 1))]),
        "step": "reach" if i < 40 else "place",
    }


def write_episode(root: Path, task: str, n: int, model: str | None, seed: int) -> Path:
    rng = np.random.default_rng(seed)
    w = EpisodeWriter(root, meta(task, seed, model))
    for i in range(n):
        w.add(**tick(rng, i, probs=model is not None))
    return w.finish(success=seed != 2, info={"placed_error_m": 0.01 * seed, "steps": 2})


@pytest.fixture
def episodes(tmp_path: Path) -> Path:
    """Three finished episodes (150, 90 and 200 ticks) under ``tmp_path / "episodes"``."""
    root = tmp_path / "episodes"
    for seed, (task, n, model) in enumerate(EPISODES):
        write_episode(root, task, n, model, seed)
    return root
