"""The classifier as the live loop uses it: a protocol any streaming classifier fits."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Classifier(Protocol):
    """A streaming classifier: both patches per tick, state per patch."""

    classes: tuple[str, ...]

    def step(self, frames: np.ndarray) -> np.ndarray:
        """``(2, 301)`` frames in, ``(2, n_classes)`` probabilities out."""

    def reset(self, side: str | None = None) -> None:
        """Clear the recurrent state of one patch (or both)."""
