"""Intents the live loop accepts through its command queue (thread-safe, never blocking).

The console sends these very classes (``smi_console.server.live`` re-exports them), so
its adapter forwards them unchanged. The injection intents (Inject, StopInject, Poke) are
the frame source's (:mod:`smi_console.sources.intents`), re-exported here. Every intent is
a small frozen dataclass; the loop applies the queued ones at the start of its next 100 Hz
tick, in order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from smi_console.sources.intents import Inject, Poke, StopInject

__all__ = [
    "BaseLock", "EStop", "Inject", "Intent", "Poke", "Release", "ResetScene", "StopInject", "SwapModel",
    "Teleop",
]  # fmt: skip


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
class BaseLock:
    """Lock or free the mobile base: locked, the wheel commands are computed but not applied
    (the arms and grippers still follow), so a misread push or pull cannot drive the base
    during work that does not need it."""

    locked: bool  # new state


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
    classifier: Any = None  # or a loaded Classifier (see smi_console.control.classifier)
    name: str | None = None  # shown in snapshots (default: the folder name)


Intent = Inject | StopInject | Poke | EStop | Release | Teleop | BaseLock | ResetScene | SwapModel
