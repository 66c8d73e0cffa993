"""Fixtures of the console tests: a small learnable store, a console on the idle loop."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from smi_console.classes import CLASS_SLUGS
from smi_console.data.meta import TrajectoryMeta
from smi_console.server import ConsoleState, IdleLoop, ModelRegistry, ServerConfig, create_app
from smi_console.server.dataset import Dataset
from smi_console.skin.frame import FRAME_WIDTH, TRAJECTORY_STEPS

LOCAL = "http://127.0.0.1:8000"  # the base URL of in-process clients (a loopback Host)
LOCAL_WS = "ws://127.0.0.1:8000"  # websocket_connect needs absolute URLs for that Host


def learnable_trajectories(
    classes: tuple[str, ...], per_class: int, seed: int = 0
) -> list[tuple[np.ndarray, TrajectoryMeta]]:
    """Trajectories whose class is written in a block of columns (easy to learn)."""
    rng = np.random.default_rng(seed)
    out = []
    width = FRAME_WIDTH // len(CLASS_SLUGS)
    for label in classes:
        c = CLASS_SLUGS.index(label)
        for k in range(per_class):
            x = rng.uniform(0.0, 0.2, (TRAJECTORY_STEPS, FRAME_WIDTH)).astype(np.float32)
            x[:, c * width : (c + 1) * width] += 0.7
            side = "left" if k % 2 else "right"
            out.append((x, TrajectoryMeta(label=label, side=side, operator="alice", seed=k)))
    return out


def fill_store(directory: Path, classes: tuple[str, ...], per_class: int) -> Dataset:
    """A dataset in ``directory`` holding ``per_class`` learnable trajectories per class."""
    ds = Dataset(directory)
    ds.call(lambda s: s.append_many(learnable_trajectories(classes, per_class)))
    return ds


@pytest.fixture
def console_state(tmp_path: Path) -> Iterator[ConsoleState]:
    """A console on the idle loop with an empty store and registry (no viser)."""
    loop = IdleLoop()
    loop.start()
    ds = Dataset(tmp_path / "data")
    state = ConsoleState(
        ServerConfig(port=0, viser=False, max_upload_bytes=64 * 1024),
        loop,
        dataset=ds,
        registry=ModelRegistry(tmp_path / "models"),
    )
    yield state
    loop.stop()
    ds.close()


@pytest.fixture
def client(console_state: ConsoleState) -> Iterator[TestClient]:
    """An in-process client of the app."""
    with TestClient(create_app(console_state), base_url=LOCAL) as c:
        yield c


def tiny_model(folder: Path, seed: int = 0) -> Path:
    """A real (untrained) classifier checkpoint with a few hundred parameters."""
    import torch

    from smi_console.classifier.checkpoint import ModelInfo, save_model
    from smi_console.classifier.model import ContactLSTM, ModelConfig

    torch.manual_seed(seed)
    cfg = ModelConfig(encoder=(4,), hidden=4, classifier=(4,), predictor=(4,))
    info = ModelInfo(
        config=cfg,
        classes=CLASS_SLUGS,
        columns=tuple(range(FRAME_WIDTH)),
        modalities=("force", "proximity", "acceleration"),
        mean=np.zeros(FRAME_WIDTH, np.float32),
        std=np.ones(FRAME_WIDTH, np.float32),
    )
    return save_model(folder, ContactLSTM(cfg), info)
