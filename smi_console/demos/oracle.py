"""A perfect classifier, for the interface's baseline: it names the motion the hand
performs while the hand touches, and No touch otherwise."""

from __future__ import annotations

import numpy as np

from smi_console.classes import CLASS_SLUGS, NO_TOUCH
from smi_console.sources.sim import SimSource

TOUCH_N = 0.3  # total pad force above which the oracle counts the patch as touched (N)


class OracleClassifier:
    """Fits :class:`smi_console.control.classifier.Classifier`; the demo runner tells it
    what is performed (``performing``), the source tells it whether the hand touches."""

    classes: tuple[str, ...] = CLASS_SLUGS

    def __init__(self, source: SimSource) -> None:
        self.source = source
        self.performing: dict[str, str | None] = {"left": None, "right": None}

    def step(self, frames: np.ndarray) -> np.ndarray:
        out = np.zeros((2, len(self.classes)))
        touch = self.source.contact_force()
        for k, side in enumerate(("left", "right")):
            motion = self.performing[side]
            name = motion if motion is not None and touch[k] > TOUCH_N else NO_TOUCH
            out[k, self.classes.index(name)] = 1.0
        return out

    def reset(self, side: str | None = None) -> None:
        return None
