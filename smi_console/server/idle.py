"""A live loop without physics: the console's stand-in when no simulation is available.

It ticks at 100 Hz, publishes the loop's own snapshot type with empty skin frames and
zero commands (:func:`~smi_console.control.snapshot.blank_snapshot`), and keeps the real
safety semantics (latching e-stop, teleop flag), so every page and API call works; the
banner on the page says that the simulation is off. An injection is only shown (there is
no hand to perform it).
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.control.history import FrameRing
from smi_console.control.safety import SafetyState
from smi_console.control.snapshot import Snapshot, blank_snapshot
from smi_console.control.timing import Pacer
from smi_console.server.live import (
    BaseLock,
    Command,
    EStop,
    Inject,
    Release,
    ResetScene,
    StopInject,
    SwapModel,
    Teleop,
)
from smi_console.skin.frame import FRAME_SHAPE, RATE_HZ, TRAJECTORY_STEPS
from smi_console.sources.base import Injection, SourceStatus
from smi_console.worker import Worker


class IdleLoop:
    """Ticks at 100 Hz with empty frames; commands change only the safety/teleop state.

    Args:
        reason: why there is no simulation (shown on the page).
        history: frames kept for recording.
    """

    def __init__(
        self, reason: str = "simulation not available", history: int = 4 * TRAJECTORY_STEPS
    ) -> None:
        self.reason = reason
        self._queue: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self._ring = FrameRing(history)
        self._worker = Worker("smi-idle-loop", self._run)
        self._estop = False
        self._teleop = False
        self._base_locked = False
        self._model: str | None = None
        self._inject_until = 0.0
        self._injecting: dict[str, Injection] | None = None
        self._view = self._snapshot(0, 0.0)

    simulation = False  # no physics behind it
    error: str | None = None  # its ticks cannot fail

    def _snapshot(self, seq: int, t: float) -> Snapshot:
        safety = SafetyState(
            estop=self._estop,
            watchdog=False,
            malformed=False,
            side_stopped=(True, True),
            counts={},
            last_event=None,
        )
        source = SourceStatus(
            kind="sim",
            name=f"no simulation ({self.reason})",
            can_inject=True,
            note="no physics: an injection is only shown, nothing touches the patches",
            injecting=self._injecting,
        )
        return blank_snapshot(
            seq,
            t,
            safety=safety,
            teleop=self._teleop,
            base_locked=self._base_locked,
            classes=CLASS_SLUGS,
            source=source,
            model=self._model,
        )

    def start(self) -> None:
        """Start the tick thread."""
        self._worker.start()

    def stop(self) -> None:
        """Stop and join the tick thread."""
        self._worker.stop()

    def submit(self, command: Command) -> None:
        """Queue a command for the next tick."""
        self._queue.put(command)

    def snapshot(self) -> Snapshot:
        """The latest snapshot."""
        return self._view

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` frames."""
        return self._ring.last(n)

    def history_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n`` frames; no patch delivered any (there are no patches)."""
        return self._ring.last_with_validity(n)

    def _apply(self, cmd: Command, t: float) -> None:
        if isinstance(cmd, EStop):
            self._estop = True
            self._teleop = False
        elif isinstance(cmd, Release):
            self._estop = False
        elif isinstance(cmd, Teleop):
            self._teleop = bool(cmd.enabled) and not self._estop
        elif isinstance(cmd, BaseLock):
            self._base_locked = bool(cmd.locked)
        elif isinstance(cmd, SwapModel):
            self._model = cmd.name or (None if cmd.model_dir is None else Path(cmd.model_dir).name)
        elif isinstance(cmd, Inject):
            until = None if cmd.hold else t + cmd.duration_s
            self._injecting = {s: Injection(cmd.motion, t, until) for s in cmd.sides}
            self._inject_until = float("inf") if until is None else until
        elif isinstance(cmd, StopInject | ResetScene):
            self._injecting = None

    def _run(self, stop: threading.Event) -> None:
        period = 1.0 / RATE_HZ
        seq, t = 0, 0.0
        frame = np.zeros(FRAME_SHAPE, np.float32)
        frame.setflags(write=False)
        pacer = Pacer(period)
        while not stop.is_set():
            while True:
                try:
                    self._apply(self._queue.get_nowait(), t)
                except queue.Empty:
                    break
            if self._injecting is not None and t >= self._inject_until:
                self._injecting = None
            self._ring.push(frame, (False, False))
            seq += 1
            t = seq * period
            self._view = self._snapshot(seq, t)
            pacer.wait(stop.wait)
