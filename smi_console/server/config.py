"""Configuration of the operator console server."""

from __future__ import annotations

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
        viser_port: viser port (0 picks a free one; viser may shift a busy port).
        token: access token; required (generated if ``None``) for non-loopback hosts.
        data_dir: dataset store folder (created on first use).
        models_dir: model registry folder (versions, active pointer).
        stream_hz: websocket stream rate of probabilities, commands and safety.
        pose_hz: viser body-pose update rate.
        heatmap_hz: viser heatmap colour update rate.
        max_upload_bytes: largest accepted import upload.
        viser: start the 3D view (tests of the API alone turn it off).
        train_priority: ``idle`` (SCHED_IDLE: the live loop always first, training may
            starve on a busy machine) or ``nice`` (niceness +10 only).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 8080
    token: str | None = None
    data_dir: Path | None = None
    models_dir: Path | None = None
    stream_hz: float = 25.0
    pose_hz: float = 30.0
    heatmap_hz: float = 30.0
    max_upload_bytes: int = 256 * 1024 * 1024
    viser: bool = True
    train_priority: Literal["idle", "nice"] = "idle"

    def __post_init__(self) -> None:
        for name in ("stream_hz", "pose_hz", "heatmap_hz"):
            v = getattr(self, name)
            if not 0.5 <= v <= 240.0:
                raise ConfigError(f"{name} must lie in [0.5, 240] Hz, got {v}")
        if not 0 <= self.port <= 65535 or not 0 <= self.viser_port <= 65535:
            raise ConfigError(f"ports must lie in [0, 65535], got {self.port}, {self.viser_port}")
        if self.max_upload_bytes < 1024:
            raise ConfigError(f"max_upload_bytes must be >= 1024, got {self.max_upload_bytes}")
