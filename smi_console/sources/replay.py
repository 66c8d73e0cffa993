"""Recorded frames played back, one per tick: an array, a ``.npy`` file or a store.

The live loop paces it (real time in the console; as fast as possible through
``TeleopLoop.run(realtime=False)``, ``skin health`` or ``skin-send --rate``). A store is
played as two lanes, one per patch: each patch plays its own trajectories in id order, so
both patches carry recorded data at once (a trajectory is one patch's recording). At the
end it goes silent (the watchdog stops the robot) or, with ``loop``, starts again.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smi_console.errors import ShapeError, SourceError
from smi_console.skin.frame import FRAME_SHAPE, RATE_HZ, SIDES

from .base import SourceFrame, SourceStatus
from .intents import SourceIntent

CANNOT_INJECT = "a recording is played back: the simulated hand cannot touch it"


class ReplaySource:
    """Plays stored frames ``(T, 2, 301)`` one per tick.

    Args:
        frames: the recording (any values: malformed ones exercise the safety layer).
        valid: ``(T, 2)`` which patch delivered at each step (default: both, always).
        loop: start again at the end instead of going silent.
        name: where it comes from, for the page.
        kind: ``replay``, or ``bag`` for a bag played through this class.
    """

    def __init__(
        self,
        frames: np.ndarray,
        *,
        valid: np.ndarray | None = None,
        loop: bool = False,
        name: str = "replay",
        kind: str = "replay",
    ) -> None:
        arr = np.asarray(frames)
        if arr.ndim != 3 or arr.shape[1:] != FRAME_SHAPE:
            raise ShapeError(f"a replay needs (T, 2, 301) frames, got {arr.shape}")
        self.frames = arr
        if valid is None:
            valid = np.ones((len(arr), 2), bool)
        self.valid = np.asarray(valid, bool)
        if self.valid.shape != (len(arr), 2):
            raise ShapeError(f"valid must be ({len(arr)}, 2), got {self.valid.shape}")
        self.loop = loop
        self.name = name
        self.kind = kind
        self.index = 0
        self.passes = 0  # completed plays of the whole recording

    def begin(self, t: float) -> None:
        """Nothing to drive."""

    def read(self, t: float) -> SourceFrame | None:
        """The next stored frame (``None`` after the end unless looping)."""
        if self.index >= len(self.frames):
            if not self.loop or len(self.frames) == 0:
                return None
            self.index = 0
            self.passes += 1
        k = self.index
        self.index += 1
        values = self.frames[k]
        valid = (bool(self.valid[k, 0]), bool(self.valid[k, 1]))
        if not any(valid):
            return None
        return SourceFrame(values, valid, stamp=k / RATE_HZ, seq=k)

    def handle(self, intent: SourceIntent, t: float) -> bool:
        """A replay cannot inject motions."""
        return False

    def status(self) -> SourceStatus:
        """Replay position."""
        return SourceStatus(
            kind=self.kind,  # type: ignore[arg-type]
            name=self.name,
            note=CANNOT_INJECT,
            position=(self.index, len(self.frames)),
            looping=self.loop,
            ended=not self.loop and self.index >= len(self.frames),
        )

    def reset(self) -> None:
        """Rewind."""
        self.index = 0

    def close(self) -> None:
        """Nothing held."""


def store_lanes(path: str | Path, *, ids: list[int] | None = None) -> np.ndarray:
    """``(T, 2, 301)``: a store's trajectories, each patch playing its own in id order.

    The shorter lane is padded with its last frame (the patch at rest where it ended).
    """
    from smi_console.data.store import Store

    with Store.open(path, readonly=True) as store:
        recs = store.records()
        if ids is not None:
            wanted = set(ids)
            recs = [r for r in recs if r.id in wanted]
        lanes: dict[str, list[np.ndarray]] = {s: [] for s in SIDES}
        for r in recs:
            lanes[r.side].append(store.get(r.id).signals)
    if not any(lanes.values()):
        raise SourceError(f"{path}: the store has no trajectory to replay")
    cat = {s: np.concatenate(v) if v else None for s, v in lanes.items()}
    n = max(len(a) for a in cat.values() if a is not None)
    out = np.zeros((n, *FRAME_SHAPE), np.float32)
    for k, side in enumerate(SIDES):
        a = cat[side]
        if a is None:
            a = np.zeros((1, FRAME_SHAPE[1]), np.float32)
        out[: len(a), k] = a
        out[len(a) :, k] = a[-1]
    return out


def open_replay(path: str | Path, *, loop: bool = True) -> ReplaySource:
    """A replay of a store folder or a ``.npy`` of ``(T, 2, 301)`` frames."""
    p = Path(path)
    if not p.exists():
        raise SourceError(f"{p}: no such store or .npy file to replay")
    if p.is_dir():
        frames = store_lanes(p)
    elif p.suffix == ".npy":
        try:
            frames = np.load(p, allow_pickle=False, mmap_mode="r")
        except (ValueError, OSError) as exc:
            raise SourceError(f"{p}: not a readable .npy file ({exc})") from exc
        if frames.ndim != 3 or frames.shape[1:] != FRAME_SHAPE:
            raise SourceError(
                f"{p}: a replay needs (T, 2, 301) frames, the file holds {frames.shape}"
            )
    else:
        raise SourceError(f"{p}: replay a store folder or a .npy file of (T, 2, 301) frames")
    return ReplaySource(frames, loop=loop, name=f"replay of {p.name}")
