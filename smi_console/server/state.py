"""The console's shared state: the live loop, the store, the models, the jobs, one lock."""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass
from typing import Any

from smi_console.control.snapshot import Snapshot
from smi_console.errors import StateConflictError, UnknownNameError
from smi_console.server.auth import resolve_token
from smi_console.server.colors import HEAT_MODALITIES
from smi_console.server.config import ServerConfig
from smi_console.server.encode import snapshot_json
from smi_console.server.health import LiveHealth
from smi_console.server.live import Inject, LiveLoop


@dataclass
class Revisions:
    """Counters the page watches to refetch lists (several tabs see the same state)."""

    store: int = 0  # trajectories changed
    models: int = 0  # registry changed
    job: int = 0  # training job progressed


class ConsoleState:
    """Everything the routers touch. Actions run under :attr:`lock`, one at a time.

    Args:
        config: server configuration.
        loop: the live loop (started and stopped by the server, not here).
        dataset: the trajectory store adapter, ``None`` when unavailable.
        registry: the model registry, ``None`` when unavailable.
        jobs: the training job manager, ``None`` when unavailable.
        banners: notices shown on the page (e.g. "classifier disabled").
    """

    def __init__(
        self,
        config: ServerConfig,
        loop: LiveLoop,
        *,
        dataset: Any | None = None,
        registry: Any | None = None,
        jobs: Any | None = None,
        banners: list[str] | None = None,
    ) -> None:
        self.config = config
        self.loop = loop
        self.health = LiveHealth(loop)
        self.dataset = dataset
        self.registry = registry
        self.jobs = jobs
        self.banners = list(banners or [])
        self.token = resolve_token(config.host, config.token)
        self.lock = threading.RLock()
        self.revs = Revisions()
        self.viser_url: str | None = None  # set once viser is up (``/viser/`` when proxied)
        self.viser_port: int | None = None  # loopback port of viser (for the relay)
        self.last_inject: Inject | None = None
        # the simulated operator's name: injections that name none play it, recordings
        # store it (``SourceSpec.operator``; set by the bootstrap)
        self.operator: str = "default"
        self.heat_modality: str = "force"  # shared by the page's 2D view and the 3D view
        self.scene_view: Any | None = None  # the 3D view, when one runs
        self.recording: dict[str, Any] | None = None
        self.started = time.time()
        self._enc_lock = threading.Lock()
        self._enc: tuple[Snapshot | None, Any, str] = (None, None, "")

    def set_heat_modality(self, modality: str) -> None:
        """Colour every page's and the 3D view's heatmaps by ``modality`` (one action).

        Raises:
            UnknownNameError: not one of the heatmap modalities.
        """
        if modality not in HEAT_MODALITIES:
            raise UnknownNameError("heatmap modality", modality, HEAT_MODALITIES)
        with self.lock:
            self.heat_modality = modality
            if self.scene_view is not None and hasattr(self.scene_view, "set_modality"):
                self.scene_view.set_modality(modality)

    def check_can_inject(self) -> None:
        """Raise unless the loop's frame source can perform motions.

        Raises:
            StateConflictError: it cannot (a real skin, a recording), with the reason.
        """
        src = self.loop.snapshot().source
        if src is not None and not src.can_inject:
            raise StateConflictError(
                f"the frame source ({src.name}) cannot inject motions: {src.note}; "
                "touch the patch itself, or serve with --source sim"
            )

    def tick_json(self, snap: Snapshot | None = None, *, with_frames: bool = True) -> dict:
        """The loop's latest tick (or ``snap``) as JSON, with the loop's own error."""
        loop = self.loop
        return snapshot_json(
            snap or loop.snapshot(),
            simulation=loop.simulation,
            loop_error=loop.error,
            with_frames=with_frames,
        )

    def encoded_stream(self) -> str:
        """The stream message for the current tick, encoded once and shared by all clients."""
        view = self.loop.snapshot()
        extra = self.extra_status(view)
        rec = extra["recording"]
        job = extra["job"] or {}
        key = (
            tuple(extra["revs"].values()),
            None if rec is None else tuple(rec.get(k) for k in ("label", "done", "finished")),
            (job.get("state"), job.get("epoch")),
            tuple(extra["banners"]),
            extra["view"]["modality"],
        )
        with self._enc_lock:
            if self._enc[0] is view and self._enc[1] == key:  # by identity: seq restarts
                return self._enc[2]
            msg = self.tick_json(view)
            msg.update(extra)
            text = json.dumps(msg, separators=(",", ":"), default=str)
            self._enc = (view, key, text)
            return text

    def extra_status(self, view: Snapshot | None = None) -> dict[str, Any]:
        """Non-tick state: revisions, recording, the job's latest progress, banners.

        The job part is a summary (state, epoch, the latest epoch's numbers): the page
        fetches ``/api/train`` for the curves and results when ``revs.job`` changes.
        """
        job = self.jobs.summary() if self.jobs is not None else None
        banners = list(self.banners)
        loop_error = self.loop.error
        if loop_error:
            banners.append(f"Live loop error (e-stop latched): {loop_error}")
        if (view or self.loop.snapshot()).model is None:
            banners.append(
                "Classifier off: no model is active. Record trajectories and retrain on the "
                "Train tab, activate a model there, or start with --model DIR."
            )
        return {
            "revs": {"store": self.revs.store, "models": self.revs.models, "job": self.revs.job},
            "recording": None if self.recording is None else dict(self.recording),
            "job": job,
            "banners": banners,
            "view": {"modality": self.heat_modality},
        }
