"""What the live loop reads from: frame sources and classifiers, as protocols.

The chain after the source does not know where frames come from (design.md): the
simulated patches with the operator hand (:mod:`.sim_source`), a replay of stored frames
(:class:`ReplaySource`), later a network stream. Each 100 Hz tick the loop calls
``before_step`` on every physics step it takes, then ``read`` once.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from smi_console.errors import ShapeError


@runtime_checkable
class FrameSource(Protocol):
    """Anything that yields one ``(2, 301)`` skin frame per 100 Hz tick."""

    def begin(self, t: float) -> None:
        """Called at loop time ``t`` before the tick's physics (drive a hand, or nothing)."""

    def read(self, t: float) -> np.ndarray | None:
        """The frame of the tick that just ended, or ``None`` if none arrived."""

    def handle(self, intent: Any, t: float) -> bool:
        """Apply an injection intent (Inject, StopInject, Poke); ``False`` if unsupported."""

    def status(self) -> dict[str, Any] | None:
        """What the source is doing (for snapshots), ``None`` when idle."""

    def reset(self) -> None:
        """Back to idle."""


@runtime_checkable
class Classifier(Protocol):
    """A streaming classifier: both patches per tick, state per patch."""

    classes: tuple[str, ...]

    def step(self, frames: np.ndarray) -> np.ndarray:
        """``(2, 301)`` frames in, ``(2, n_classes)`` probabilities out."""

    def reset(self, side: str | None = None) -> None:
        """Clear the recurrent state of one patch (or both)."""


class ReplaySource:
    """Replays stored frames ``(T, 2, 301)`` one per tick; ``None`` after the end (or loops).

    Args:
        frames: the recording (any values: malformed ones exercise the safety layer).
        loop: start again at the end instead of going silent.
    """

    def __init__(self, frames: np.ndarray, loop: bool = False) -> None:
        arr = np.asarray(frames)
        if arr.ndim != 3 or arr.shape[1] != 2:
            raise ShapeError(f"ReplaySource: expected (T, 2, 301) frames, got {arr.shape}")
        self.frames = arr
        self.loop = loop
        self.index = 0

    def begin(self, t: float) -> None:
        """Nothing to drive."""

    def read(self, t: float) -> np.ndarray | None:
        """The next stored frame."""
        if self.index >= len(self.frames):
            if not self.loop:
                return None
            self.index = 0
        out = self.frames[self.index]
        self.index += 1
        return out

    def handle(self, intent: Any, t: float) -> bool:
        """A replay cannot inject motions."""
        return False

    def status(self) -> dict[str, Any] | None:
        """Replay position."""
        return {"replay": self.index, "of": len(self.frames)}

    def reset(self) -> None:
        """Rewind."""
        self.index = 0
