"""How skin frames and labels lie in a ROS 2 bag: types, topics, stamps, the timeline.

Two message types, shipped as the ROS 2 package ``ros/smi_msgs`` (build it to read a bag
in ROS) and registered here into a ``rosbags`` typestore at run time, so writing and
reading a bag needs no ROS installation:

- ``smi_msgs/msg/SkinFrame`` on ``/smi/skin/left`` and ``/smi/skin/right``: one patch at
  one 100 Hz tick (``header.stamp`` sensor time, ``seq`` the tick number, ``valid``, the
  301 values in the store's layout, see :mod:`smi_console.skin.frame`).
- ``smi_msgs/msg/SkinLabel`` on ``/smi/label``: START and END of a labelled span of
  frames on one patch (one stored trajectory), with its class, length, signal hash and
  full metadata as JSON.

The ``.msg`` texts below are the same as the files in ``ros/smi_msgs/msg/`` (a test fails
when they drift apart); docs/ros.md explains the layout.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any, Literal, NamedTuple

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from smi_console.data.codec import signal_hash
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.records import Trajectory
from smi_console.errors import ConfigError, ShapeError
from smi_console.skin.frame import FRAME_WIDTH, RATE_HZ, SIDES, Side, validate_frames

SKIN_FRAME_TYPE = "smi_msgs/msg/SkinFrame"
SKIN_LABEL_TYPE = "smi_msgs/msg/SkinLabel"
SKIN_FRAME_MSG = """\
# One skin patch of the Skin-Machine Interface at one 100 Hz tick.
# Layout of values: 43 cells in the canonical (mirrored) cell order, 7 channels a cell
# (f1 f2 f3 p ax ay az), cell-major: values[7 * cell + channel], each in [0, 1].

std_msgs/Header header  # stamp: sensor time of the tick; frame_id: the patch site, e.g. left_patch
uint32 seq              # tick number on the source's 100 Hz clock, shared by both patches
string patch            # "left" or "right"
bool valid              # false: the source flagged this frame unusable (values as sent)
float32[301] values     # the patch frame; fixed length: the layout is part of the type
"""
SKIN_LABEL_MSG = """\
# A labelled span of SkinFrame messages on one patch: one trajectory of an SMI store.
# START marks the span's first frame, END its last (both inclusive, matched on the
# frames' header.stamp); spans on one patch never overlap.

uint8 START=0
uint8 END=1

std_msgs/Header header  # stamp: header.stamp of the span's first (START) or last (END) frame
uint8 event             # START or END
string patch            # "left" or "right": the span lies on /smi/skin/<patch>
string label            # contact-motion class slug, e.g. torque-left
uint32 steps            # frames in the span; 0 = not known (yet)
string signal_sha256    # SHA-256 of the span's (steps, 301) values, see docs/ros.md; "" = none
string meta_json        # the trajectory's full metadata as one JSON object; "" = none
"""

SKIN_TOPICS: dict[Side, str] = {side: f"/smi/skin/{side}" for side in SIDES}
LABEL_TOPIC = "/smi/label"
FRAME_IDS: dict[Side, str] = {side: f"{side}_patch" for side in SIDES}  # sites in robot.xml
TICK_NS = round(1e9 / RATE_HZ)  # 10 ms between consecutive frames
START, END = 0, 1

BagStorage = Literal["sqlite3", "mcap"]
BAG_STORAGES: tuple[BagStorage, ...] = ("sqlite3", "mcap")
# The base types (std_msgs/Header): identical in Humble and Jazzy; Jazzy for the hashes.
BASE_STORE = Stores.ROS2_JAZZY
SHIPPED_MSGS = {SKIN_FRAME_TYPE: SKIN_FRAME_MSG, SKIN_LABEL_TYPE: SKIN_LABEL_MSG}


def skin_typestore() -> Typestore:
    """A fresh ROS 2 typestore with ``SkinFrame`` and ``SkinLabel`` registered."""
    store = get_typestore(BASE_STORE)
    for name, text in SHIPPED_MSGS.items():
        store.register(get_types_from_msg(text, name))
    return store


def stamp_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class SkinTick(NamedTuple):
    """One patch's frame at one tick, as a bag reader yields it."""

    stamp_ns: int  # header.stamp: sensor time, ns since the epoch
    side: Side
    seq: int  # tick number on the source's clock (both patches share it)
    valid: bool  # False: the source flagged the frame
    values: np.ndarray  # (301,) float32, finite, in [0, 1]


class PatchFrames(NamedTuple):
    """Frames of one patch topic, in the bag's time order."""

    side: Side
    stamps_ns: np.ndarray  # (N,) int64
    seq: np.ndarray  # (N,) int64
    valid: np.ndarray  # (N,) bool
    values: np.ndarray  # (N, 301) float32

    @classmethod
    def stack(cls, side: Side, ticks: list[SkinTick]) -> PatchFrames:
        """Frames from ticks of one side."""
        return cls(
            side,
            np.fromiter((t.stamp_ns for t in ticks), np.int64, len(ticks)),
            np.fromiter((t.seq for t in ticks), np.int64, len(ticks)),
            np.fromiter((t.valid for t in ticks), bool, len(ticks)),
            np.stack([t.values for t in ticks])
            if ticks
            else np.empty((0, FRAME_WIDTH), np.float32),
        )


TrajectoryLike = Trajectory | tuple[np.ndarray, TrajectoryMeta]


class Placed(NamedTuple):
    """One trajectory placed on a bag's timeline (what the writers write)."""

    signals: np.ndarray  # (T, 301) float32, validated
    meta: TrajectoryMeta
    tid: int | None  # its id in the store it came from, if any
    sha256: str  # its signal hash (smi_console.data.codec.signal_hash)
    first_tick: int  # seq of its first frame: ticks since the bag's first frame
    start_ns: int  # header.stamp of its first frame

    @property
    def stamps_ns(self) -> np.ndarray:
        """``(T,)`` int64 stamps of its frames, :data:`TICK_NS` apart."""
        return self.start_ns + TICK_NS * np.arange(len(self.signals), dtype=np.int64)


def place(items: Iterable[TrajectoryLike], start_ns: int | None = None) -> Iterator[Placed]:
    """Lay trajectories one after another on one 100 Hz timeline, lazily.

    Args:
        items: store trajectories or ``(signals, meta)`` pairs, in bag order.
        start_ns: stamp of the first frame; default the first trajectory's ``created``
            time, rounded down to a whole tick (so the same data gives the same bag).

    Raises:
        ShapeError, InvalidFrameError: signals that are not ``(T, 301)`` in [0, 1].
    """
    tick = 0
    for i, item in enumerate(items):
        if isinstance(item, Trajectory):
            signals, meta, tid = item.signals, item.record.meta, item.record.id
        else:
            (signals, meta), tid = item, None
        arr = validate_frames(signals, name=f"trajectory {i} signals")
        if arr.ndim != 2 or len(arr) < 1:
            raise ShapeError(
                f"trajectory {i} signals: expected (T, {FRAME_WIDTH}), got {arr.shape}"
            )
        if start_ns is None:
            start_ns = max(0, int(meta.created * 1e9) // TICK_NS * TICK_NS)
        if start_ns < 0:
            raise ConfigError(f"start_ns must be >= 0 (ns since the epoch), got {start_ns}")
        arr = np.ascontiguousarray(arr)
        yield Placed(arr, meta, tid, signal_hash(arr), tick, start_ns + tick * TICK_NS)
        tick += len(arr)
