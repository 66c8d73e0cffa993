"""A fixed-size ring of skin frames (recording and "that was wrong")."""

from __future__ import annotations

import threading

import numpy as np

from smi_console.skin.frame import FRAME_WIDTH


class FrameRing:
    """Thread-safe ring buffer of ``(2, 301)`` frames; one writer, many readers.

    Args:
        capacity: frames kept (the newest ``capacity`` ones).
    """

    def __init__(self, capacity: int) -> None:
        self._buf = np.zeros((capacity, 2, FRAME_WIDTH), np.float32)
        self._n = 0  # frames written in all
        self._lock = threading.Lock()

    @property
    def written(self) -> int:
        """Frames pushed since creation (a monotonic counter)."""
        return self._n

    def push(self, frame: np.ndarray) -> None:
        """Append one ``(2, 301)`` frame."""
        with self._lock:
            self._buf[self._n % len(self._buf)] = frame
            self._n += 1

    def last(self, n: int) -> np.ndarray:
        """A copy of the newest ``min(n, written, capacity)`` frames, oldest first."""
        with self._lock:
            k = min(n, self._n, len(self._buf))
            idx = (np.arange(self._n - k, self._n)) % len(self._buf)
            return self._buf[idx].copy()

    def since(self, count: int) -> np.ndarray:
        """Frames pushed after the counter read ``count`` (at most ``capacity``)."""
        return self.last(self._n - count)
