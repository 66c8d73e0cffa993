"""Read skin frames and labelled spans from a ROS 2 bag, without ROS.

A bag is a rosbag2 folder (sqlite3 or MCAP storage) or a single ``.db3``/``.mcap`` file,
with ``smi_msgs/msg/SkinFrame`` on one topic per patch and, optionally,
``smi_msgs/msg/SkinLabel`` on a label topic (layout: :mod:`smi_console.data.bag_layout`,
docs/ros.md). Messages are decoded with the definitions the bag carries, so a bag whose
frames have another length is refused, not misread.

The API, for a frame source that plays a bag and for the store import::

    with BagReader("run.bag") as bag:           # skin_topics=..., label_topic=...
        bag.start_ns, bag.end_ns, bag.frame_counts
        for tick in bag.ticks():                # SkinTick, in the bag's time order
            tick.stamp_ns, tick.side, tick.seq, tick.valid, tick.values  # values (301,)
        bag.spans()                             # LabelSpan per labelled trajectory
        for span, frames in bag.labelled():     # each span with its PatchFrames, streamed
            ...
    contents = read_bag("run.bag")              # everything at once: BagContents
    contents.patches["left"].values             # (N, 301) float32; .stamps_ns .seq .valid

Memory: :meth:`BagReader.ticks` and :meth:`BagReader.labelled` hold one frame (one span a
patch) at a time; :func:`read_bag` holds the whole bag (1.2 KB a frame).

Every problem with the file is one :class:`~smi_console.errors.SmiError`: a missing bag
(``StoreError``), one rosbags cannot read, a topic with another type, broken label pairs
(``CorruptFileError``), a topic the bag lacks (``UnknownNameError``, listing the bag's
topics), frames that are not 301 values (``ShapeError``) or not finite in [0, 1]
(``InvalidFrameError``).
"""

from __future__ import annotations

import os
import sqlite3
import struct
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import NamedTuple

import numpy as np
from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from smi_console.data.bag_labels import LabelSpan, cut_spans, pair_labels
from smi_console.data.bag_layout import (
    BASE_STORE,
    LABEL_TOPIC,
    SHIPPED_MSGS,
    SKIN_FRAME_TYPE,
    SKIN_LABEL_TYPE,
    SKIN_TOPICS,
    PatchFrames,
    SkinTick,
    stamp_ns,
)
from smi_console.errors import (
    CorruptFileError,
    InvalidFrameError,
    ShapeError,
    SmiError,
    StoreError,
    UnknownNameError,
)
from smi_console.skin.frame import FRAME_WIDTH, SIDES, Side

try:  # rosbags reads .db3 files with apsw, whose errors pass through while iterating
    from apsw import Error as _ApswError
except ImportError:  # pragma: no cover - a rosbags without apsw
    _ApswError = ReaderError

# What rosbags raises on damaged input, besides its own errors.
_READ_ERRORS = (
    ReaderError,
    SerdeError,
    TypesysError,
    OSError,
    ValueError,
    KeyError,
    IndexError,
    struct.error,
    EOFError,
    sqlite3.Error,
    _ApswError,
    AssertionError,
)


class BagContents(NamedTuple):
    """All of a bag: what :func:`read_bag` returns."""

    path: Path
    patches: dict[Side, PatchFrames]  # one entry per skin topic
    spans: tuple[LabelSpan, ...]  # in start order; () without a label topic

    def frames(self, span: LabelSpan) -> PatchFrames:
        """The frames of ``span`` (stamps from its start to its end, inclusive)."""
        p = self.patches[span.side]
        keep = (p.stamps_ns >= span.start_ns) & (p.stamps_ns <= span.end_ns)
        return PatchFrames(span.side, *(a[keep] for a in p[1:]))


def read_bag(
    path: str | os.PathLike[str],
    *,
    label_topic: str | None = LABEL_TOPIC,
    skin_topics: Mapping[Side, str] = SKIN_TOPICS,
) -> BagContents:
    """Read every frame and labelled span of a bag (see the module docstring for errors).

    Args:
        path: a rosbag2 folder, ``.db3`` or ``.mcap``.
        label_topic: the SkinLabel topic; ``None`` reads frames only.
        skin_topics: the SkinFrame topic of each patch to read.
    """
    with BagReader(path, label_topic=label_topic, skin_topics=skin_topics) as bag:
        ticks: dict[Side, list[SkinTick]] = {side: [] for side in bag.sides}
        for t in bag.ticks():
            ticks[t.side].append(t)
        patches = {side: PatchFrames.stack(side, ts) for side, ts in ticks.items()}
        spans = bag.spans() if label_topic is not None else ()
    return BagContents(bag.path, patches, spans)


class BagReader:
    """An open bag with skin topics; use it as a context manager (or :meth:`open`/:meth:`close`).

    Args:
        path: a rosbag2 folder, ``.db3`` or ``.mcap``.
        skin_topics: the SkinFrame topic of each patch to read (default both patches);
            every one must be in the bag.
        label_topic: the SkinLabel topic; ``None`` for frames only. It must be in the bag
            when given.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        skin_topics: Mapping[Side, str] = SKIN_TOPICS,
        label_topic: str | None = LABEL_TOPIC,
    ) -> None:
        self.path = Path(path)
        for side in skin_topics:
            if side not in SIDES:
                raise UnknownNameError("patch side", side, SIDES)
        self._skin_topics = dict(skin_topics)
        self._label_topic = label_topic
        self._reader: Reader | None = None
        self._typestore: Typestore = get_typestore(BASE_STORE)
        self._skin: dict[Side, Connection] = {}
        self._label: Connection | None = None

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> BagReader:
        """Open the bag, check its topics and types (see the module docstring for errors)."""
        if self._reader is not None:
            return self
        if not self.path.exists():
            raise StoreError(f"no bag at {self.path}: give a rosbag2 folder, .db3 or .mcap")
        with self._guard("is not a readable rosbag2 bag (folder, .db3 or .mcap)"):
            reader = Reader(self.path)
            reader.open()
        try:
            self._bind(reader)
        except BaseException:
            reader.close()
            raise
        self._reader = reader
        return self

    def close(self) -> None:
        """Close the bag (again is a no-op)."""
        reader, self._reader = self._reader, None
        if reader is not None:
            reader.close()

    def __enter__(self) -> BagReader:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ----------------------------------------------------------------- properties
    @property
    def sides(self) -> tuple[Side, ...]:
        """The patches read, in frame order (left before right)."""
        return tuple(s for s in SIDES if s in self._skin_topics)

    @property
    def start_ns(self) -> int:
        """Receive time of the bag's first message (ns)."""
        return int(self._open_reader().start_time)

    @property
    def end_ns(self) -> int:
        """Receive time just after the bag's last message (ns)."""
        return int(self._open_reader().end_time)

    @property
    def frame_counts(self) -> dict[Side, int]:
        """Number of frames on each patch topic."""
        self._open_reader()
        return {side: int(c.msgcount) for side, c in self._skin.items()}

    # ---------------------------------------------------------------------- reads
    def ticks(
        self, *, start_ns: int | None = None, stop_ns: int | None = None
    ) -> Iterator[SkinTick]:
        """Frames of every patch topic, one at a time, in the bag's (receive) time order.

        Args:
            start_ns: only messages received at or after this time; ``stop_ns``: before it.
                In bags :func:`~smi_console.data.bag_write.write_bag` writes, receive
                time equals the frames' stamps.
        """
        reader = self._open_reader()
        side_of = {c.id: side for side, c in self._skin.items()}
        with self._guard("cannot be read to its end"):
            for conn, _, raw in reader.messages(list(self._skin.values()), start_ns, stop_ns):
                yield self._frame(side_of[conn.id], raw)

    def spans(self) -> tuple[LabelSpan, ...]:
        """The labelled spans, in start order (a START without END at the end is dropped).

        Raises:
            CorruptFileError: broken START/END pairs (see :func:`pair_labels`).
        """
        reader = self._open_reader()
        if self._label is None:
            raise StoreError("this BagReader was opened without a label topic")
        decode = self._typestore.deserialize_cdr
        with self._guard("cannot be read to its end"):
            messages = (
                decode(raw, SKIN_LABEL_TYPE) for _, _, raw in reader.messages([self._label])
            )
            return pair_labels(
                messages, sides=self.sides, where=f"{self.path}: {self._label_topic}"
            )

    def labelled(self) -> Iterator[tuple[LabelSpan, PatchFrames]]:
        """Each labelled span with its frames, streamed (one span a patch in memory).

        Spans come in the order they end; a patch's frames must be in stamp order.
        """
        yield from cut_spans(self.spans(), self.ticks(), sides=self.sides, where=str(self.path))

    # ------------------------------------------------------------------- internals
    def _open_reader(self) -> Reader:
        if self._reader is None:
            raise StoreError("the bag is not open: use `with BagReader(path) as bag:`")
        return self._reader

    @contextmanager
    def _guard(self, what: str) -> Iterator[None]:
        try:
            yield
        except SmiError:
            raise
        except _READ_ERRORS as exc:
            raise CorruptFileError(f"{self.path} {what} ({exc})") from None

    def _bind(self, reader: Reader) -> None:
        """Find the topics, check their types, register the bag's own definitions."""
        topics = {c.topic: c for c in reader.connections}
        wanted = dict.fromkeys(self._skin_topics.values(), SKIN_FRAME_TYPE)
        if self._label_topic is not None:
            wanted[self._label_topic] = SKIN_LABEL_TYPE
        for topic, msgtype in wanted.items():
            if topic not in topics:
                raise UnknownNameError(f"topic in {self.path}", topic, sorted(topics))
            if topics[topic].msgtype != msgtype:
                raise CorruptFileError(
                    f"{self.path}: {topic} carries {topics[topic].msgtype}, expected {msgtype}"
                )
        self._typestore = get_typestore(BASE_STORE)  # has std_msgs/Header for old bags
        with self._guard("carries message definitions that do not parse"):
            for topic, msgtype in wanted.items():
                msgdef = topics[topic].msgdef
                if msgdef.format == MessageDefinitionFormat.MSG:
                    types = get_types_from_msg(msgdef.data, msgtype)
                elif msgdef.format == MessageDefinitionFormat.IDL:
                    types = get_types_from_idl(msgdef.data)
                else:  # an old bag without definitions: assume the shipped layout
                    types = get_types_from_msg(SHIPPED_MSGS[msgtype], msgtype)
                self._typestore.register(types)
        self._skin = {side: topics[t] for side, t in self._skin_topics.items()}
        self._label = topics[self._label_topic] if self._label_topic is not None else None

    def _frame(self, side: Side, raw: bytes) -> SkinTick:
        msg = self._typestore.deserialize_cdr(raw, SKIN_FRAME_TYPE)
        where = f"{self.path}: {self._skin_topics[side]} seq {msg.seq}"
        values = np.asarray(msg.values)
        if values.shape != (FRAME_WIDTH,):
            raise ShapeError(
                f"{where}: values has {values.size} elements, a skin frame has {FRAME_WIDTH}"
            )
        values = values.astype(np.float32, copy=False)
        finite = np.isfinite(values)
        if not finite.all() or values.min() < 0.0 or values.max() > 1.0:
            ok = values[finite]
            raise InvalidFrameError(
                f"{where}: values must be finite and in [0, 1]: {values.size - ok.size} are "
                f"NaN/inf, the others span [{ok.min(initial=0):.4g}, {ok.max(initial=0):.4g}]"
            )
        if msg.patch not in ("", side):
            raise CorruptFileError(f"{where}: the frame says patch {msg.patch!r}, the topic {side}")
        return SkinTick(stamp_ns(msg.header.stamp), side, int(msg.seq), bool(msg.valid), values)
