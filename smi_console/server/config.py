"""Configuration of the operator console server."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from smi_console.errors import ConfigError


@dataclass(frozen=True)
class ServerConfig:
    """How ``smi-console serve`` binds and paces its parts.

    Attributes:
        host: address FastAPI (and viser) bind; loopback needs no token.
        port: FastAPI port (0 picks a free one).
        viser_port: viser's own port, on loopback only (0 picks a free one; viser may
            shift a busy port); browsers reach viser through the console's ``/viser/``
            relay, which checks Host, Origin and the token like every request.
        token: access token; required (generated if ``None``) for non-loopback hosts.
        data_dir: dataset store folder (created on first use).
        models_dir: model registry folder (versions, active pointer).
        stream_hz: websocket stream rate of probabilities, commands and safety.
        pose_hz: viser body-pose update rate.
        heatmap_hz: viser heatmap colour update rate.
        max_upload_bytes: largest accepted import upload.
        viser: start the 3D view (tests of the API alone turn it off).
        view_fps: frame-rate cap of the 3D view's rendering in the browser (0: the
            browser's own rate, often 60 Hz); rendering in software WebGL costs about a
            core per page at 60 Hz, which a console on the same machine needs.
        priority: niceness the console's threads ask for (below 0 needs ``CAP_SYS_NICE``
            or root; without it they keep the process's own). The live loop's thread
            asks for its own, higher one (``LoopConfig.priority``). Threads that share the
            GIL with the loop run above a browser on the same machine, so none of them is
            preempted while the loop waits for the GIL.
        train_priority: ``idle`` (SCHED_IDLE: the live loop always first, training may
            starve on a busy machine) or ``nice`` (niceness +10 only).
        train_threads: torch threads of a retrain; ``None``: the cores beyond two (the
            live loop's and the server's), 1 to 4, at ``idle`` priority; 1 at ``nice``. On
            2 cores a second thread gained nothing beside the live loop (a quick update
            147 s against 145 s, docs/results/iterative-loop.md).
        loop: where the live loop runs: ``process`` (a child process of its own, so the
            server's threads do not share its interpreter lock; server/loop_process.py)
            or ``thread`` (a thread of the server's process).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 0
    token: str | None = None
    data_dir: Path | None = None
    models_dir: Path | None = None
    stream_hz: float = 25.0
    pose_hz: float = 30.0
    heatmap_hz: float = 30.0
    max_upload_bytes: int = 256 * 1024 * 1024
    viser: bool = True
    train_priority: Literal["idle", "nice"] = "idle"
    train_threads: int | None = None
    view_fps: int = 30
    priority: int = -5
    loop: Literal["process", "thread"] = "process"

    def retrain_threads(self) -> int:
        """Torch threads a retrain gets (``train_threads`` resolved)."""
        if self.train_threads is not None:
            return self.train_threads
        spare = max(1, min(4, (os.cpu_count() or 1) - 2))
        return spare if self.train_priority == "idle" else 1

    def __post_init__(self) -> None:
        for name in ("stream_hz", "pose_hz", "heatmap_hz"):
            v = getattr(self, name)
            if not 0.5 <= v <= 240.0:
                raise ConfigError(f"{name} must lie in [0.5, 240] Hz, got {v}")
        if not 0 <= self.port <= 65535 or not 0 <= self.viser_port <= 65535:
            raise ConfigError(f"ports must lie in [0, 65535], got {self.port}, {self.viser_port}")
        if not -20 <= self.priority <= 19:
            raise ConfigError(f"priority (niceness) must lie in [-20, 19], got {self.priority}")
        if not 0 <= self.view_fps <= 240:
            raise ConfigError(f"view_fps must lie in [0, 240] (0: uncapped), got {self.view_fps}")
        if self.loop not in ("process", "thread"):
            raise ConfigError(f"loop must be 'process' or 'thread', got {self.loop!r}")
        if self.train_threads is not None and not 1 <= self.train_threads <= 64:
            raise ConfigError(f"train_threads must lie in [1, 64], got {self.train_threads}")
        if self.max_upload_bytes < 1024:
            raise ConfigError(f"max_upload_bytes must be >= 1024, got {self.max_upload_bytes}")
