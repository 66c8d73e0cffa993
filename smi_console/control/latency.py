"""End-to-end latency: from contact onset to the first non-zero command of that side."""

from __future__ import annotations

import numpy as np

from smi_console.skin.frame import SIDES


class LatencyMeter:
    """One sample per contact: onset = total force crossing ``onset_n`` from below.

    Args:
        onset_n: force (N) that counts as contact.
    """

    def __init__(self, onset_n: float = 0.5) -> None:
        self.onset_n = onset_n
        self.samples: dict[str, list[float]] = {s: [] for s in SIDES}
        self.reset()

    def reset(self) -> None:
        """Forget the current contacts (samples are kept)."""
        self._contact = np.zeros(2, dtype=bool)
        self._onset: list[float | None] = [None, None]
        self.last: dict[str, float | None] = dict.fromkeys(SIDES)

    def update(self, t: float, force_n: np.ndarray, commands: np.ndarray) -> None:
        """Tick at loop time ``t`` with per-patch force ``(2,)`` and applied ``(2, 8)``."""
        for k, side in enumerate(SIDES):
            touching = bool(force_n[k] >= self.onset_n)
            if touching and not self._contact[k]:
                self._onset[k] = t
            elif not touching:
                self._onset[k] = None
            self._contact[k] = touching
            onset = self._onset[k]
            if onset is not None and np.any(commands[k] != 0):
                self.last[side] = (t - onset) * 1e3
                self.samples[side].append(self.last[side])
                self._onset[k] = None
