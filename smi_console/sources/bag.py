"""A ROS 2 bag (sqlite3 or MCAP storage) played back as a frame source.

The bag's skin topics (layout: :mod:`smi_console.data.bag_layout`, docs/ros.md) are read
as a stream (:meth:`~smi_console.data.bag_read.BagReader.ticks`, one frame in memory at
a time), on a 100 Hz grid anchored half a tick before the first frame's own stamp (a
driver's clock offset does not matter): each tick plays at most one frame per patch, the
next one if it is stamped before the tick's end plus half a tick (jitter does not split
or merge ticks). A patch without a frame in a tick repeats its last values,
marked invalid (a bag exported from a store has one patch silent while the other plays a
trajectory, and the loop stops that side). At its end the bag starts again or goes silent.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from smi_console.data.bag_layout import SkinTick
from smi_console.errors import SmiError, SourceError
from smi_console.skin.frame import FRAME_WIDTH, SIDES

from .base import SourceFrame, SourceStatus
from .intents import SourceIntent

TICK_NS = 10_000_000
CANNOT_INJECT = "a ROS 2 bag is played back: the simulated hand cannot touch it"


class BagSource:
    """Plays ``path`` one 100 Hz tick at a time (module docstring).

    Args:
        path: the bag (a rosbag2 folder, or a ``.db3``/``.mcap`` file).
        loop: start again at the end instead of going silent.
    """

    def __init__(self, path: str | Path, *, loop: bool = True) -> None:
        from smi_console.data.bag_read import BagReader

        self.path = Path(path)
        self.loop = loop
        try:
            self._bag = BagReader(self.path, label_topic=None).open()
        except SmiError as exc:
            raise SourceError(f"cannot play the bag: {exc}") from exc
        self._start = self._bag.start_ns
        self.ticks_total = max(1, int((self._bag.end_ns - self._start) // TICK_NS) + 1)
        self._rewind()

    def _rewind(self) -> None:
        self._it: Iterator[SkinTick] = self._bag.ticks()
        self._ahead: SkinTick | None = next(self._it, None)
        self._lanes: tuple[deque[SkinTick], deque[SkinTick]] = (deque(), deque())
        if self._ahead is not None:  # the grid on the frames' own stamps, half a tick early
            self._start = self._ahead.stamp_ns - TICK_NS // 2
        self._last = np.zeros((len(SIDES), FRAME_WIDTH), np.float32)
        self.index = 0

    @property
    def _done(self) -> bool:
        return self._ahead is None and not any(self._lanes)

    def begin(self, t: float) -> None:
        """Nothing to drive."""

    def read(self, t: float) -> SourceFrame | None:
        """At most one frame per patch: the next one, if stamped before this tick's end
        (with half a tick of grace for jitter)."""
        if self._done:
            if not self.loop:
                return None
            self._rewind()
            if self._done:
                return None
        end = self._start + (self.index + 1) * TICK_NS
        self.index += 1
        while self._ahead is not None and self._ahead.stamp_ns < end + TICK_NS:  # look ahead
            self._lanes[SIDES.index(self._ahead.side)].append(self._ahead)
            self._ahead = next(self._it, None)
        valid = [False, False]
        stamp, seq = None, None
        for k, lane in enumerate(self._lanes):
            if lane and lane[0].stamp_ns < end + TICK_NS // 2:
                tick = lane.popleft()
                self._last[k] = tick.values
                valid[k] = tick.valid
                stamp, seq = tick.stamp_ns / 1e9, tick.seq
        if not any(valid):
            return None
        return SourceFrame(self._last.copy(), (valid[0], valid[1]), stamp=stamp, seq=seq)

    def handle(self, intent: SourceIntent, t: float) -> bool:
        """A bag cannot be touched."""
        return False

    def status(self) -> SourceStatus:
        """Bag position (in 100 Hz ticks)."""
        return SourceStatus(
            kind="bag",
            name=f"bag {self.path.name}",
            note=CANNOT_INJECT,
            position=(min(self.index, self.ticks_total), self.ticks_total),
            looping=self.loop,
            ended=not self.loop and self._done,
        )

    def reset(self) -> None:
        """Back to the bag's start."""
        self._rewind()

    def close(self) -> None:
        """Close the bag."""
        self._bag.close()


def open_bag(path: str | Path, *, loop: bool = True) -> BagSource:
    """The bag at ``path`` as a frame source."""
    return BagSource(path, loop=loop)
