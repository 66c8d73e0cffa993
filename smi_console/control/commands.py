"""Intents the live loop accepts through its command queue (thread-safe, never blocking).

The console sends these very classes (``smi_console.server.live`` re-exports them), so
its adapter forwards them unchanged. Every intent is a small frozen dataclass; the loop applies the
queued ones at the start of its next 100 Hz tick, in order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Inject:
    """Let the frame source perform a contact motion (the simulated hand)."""

    sides: tuple[str, ...]  # patches touched ("left", "right")
    motion: str  # class slug
    force: float = 1.0  # force level, 1 = the operator's nominal force
    duration_s: float = 2.0  # motion length (s)
    operator: str = "default"  # operator profile ("default": the first profile)
    hold: bool = False  # repeat until a StopInject arrives


@dataclass(frozen=True)
class StopInject:
    """Release the hand (ends an injection on every side)."""


@dataclass(frozen=True)
class Poke:
    """Press one cell briefly (sources that cannot, ignore it)."""

    side: str  # patch
    cell: int  # cell index in the canonical order, 0..42


@dataclass(frozen=True)
class EStop:
    """Latch the emergency stop: every command is 0 until :class:`Release`."""

    reason: str = "e-stop pressed"  # shown in the safety events


@dataclass(frozen=True)
class Release:
    """Release a latched emergency stop."""


@dataclass(frozen=True)
class Teleop:
    """Enable or disable teleoperation (disabled: commands computed but not applied)."""

    enabled: bool  # new state


@dataclass(frozen=True)
class ResetScene:
    """Put the robot back to its home keyframe and clear classifier and mapping state."""


@dataclass(frozen=True)
class SwapModel:
    """Replace the classifier (``model_dir`` and ``classifier`` both ``None``: off).

    Loading from ``model_dir`` happens on the loop thread at the next tick; pass an already
    loaded ``classifier`` to keep the tick short.
    """

    model_dir: str | None = None  # folder with a checkpoint (StreamingClassifier.load)
    classifier: Any = None  # or a loaded Classifier (see smi_console.control.source)
    name: str | None = None  # shown in snapshots (default: the folder name)


Intent = Inject | StopInject | Poke | EStop | Release | Teleop | ResetScene | SwapModel
