"""A fixed-size ring of skin frames and which patch delivered each (recording, "that was
wrong", the health panel). The live loop, the loop process's receiver in the server and
the idle stand-in each keep one."""

from __future__ import annotations

import threading

import numpy as np

from smi_console.skin.frame import FRAME_SHAPE


class FrameRing:
    """Thread-safe ring buffer of ``(2, 301)`` frames; one writer, many readers.

    Args:
        capacity: frames kept (the newest ``capacity`` ones).
    """

    def __init__(self, capacity: int) -> None:
        self._buf = np.zeros((capacity, *FRAME_SHAPE), np.float32)
        self._valid = np.zeros((capacity, FRAME_SHAPE[0]), bool)
        self._n = 0  # frames written in all
        self._lock = threading.Lock()

    @property
    def written(self) -> int:
        """Frames pushed since creation (a monotonic counter)."""
        return self._n

    def push(self, frame: np.ndarray, valid: tuple[bool, bool] = (True, True)) -> None:
        """Append one ``(2, 301)`` frame and which patch delivered it."""
        with self._lock:
            k = self._n % len(self._buf)
            self._buf[k] = frame
            self._valid[k] = valid
            self._n += 1

    def last_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the newest ``min(n, written, capacity)`` frames, oldest first, and
        ``(k, 2)`` which patch delivered each."""
        with self._lock:
            k = max(0, min(n, self._n, len(self._buf)))
            idx = (np.arange(self._n - k, self._n)) % len(self._buf)
            return self._buf[idx].copy(), self._valid[idx].copy()

    def last(self, n: int) -> np.ndarray:
        """A copy of the newest ``min(n, written, capacity)`` frames, oldest first."""
        return self.last_with_validity(n)[0]

    def since(self, count: int) -> np.ndarray:
        """Frames pushed after the counter read ``count`` (at most ``capacity``)."""
        return self.last(self._n - count)
