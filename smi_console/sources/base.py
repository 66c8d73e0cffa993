"""The frame-source protocol: what the live loop reads, whatever the frames come from.

Each 100 Hz tick the loop calls :meth:`FrameSource.begin` before its physics (a simulated
hand moves; other sources do nothing), then :meth:`FrameSource.read` once. A read gives
one :class:`SourceFrame` (both patches, which of them delivered, the sensor's timestamp
and sequence number, and the contact force where the source knows it) or ``None`` when
nothing arrived: the safety layer's watchdog then decides. :meth:`FrameSource.status`
is a typed :class:`SourceStatus` the snapshot carries to the page (what the source is,
whether it can inject, what it is doing, its stream counters).

The chain after the source does not know which one it reads (design.md). A new source is
one new module in this package implementing this protocol, plus one line in
:mod:`.spec` to name it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np

from smi_console.errors import ShapeError
from smi_console.skin.frame import FRAME_SHAPE

from .intents import SourceIntent

SourceKind = Literal["sim", "replay", "udp", "bag"]
SOURCE_KINDS: tuple[SourceKind, ...] = ("sim", "replay", "udp", "bag")
BOTH_VALID = (True, True)


@dataclass(frozen=True)
class SourceFrame:
    """One tick's skin frame as a source delivers it.

    Attributes:
        values: ``(2, 301)`` float32 (left, right); a patch that did not deliver this tick
            repeats its last values (zeros before its first frame).
        valid: per patch (left, right), whether it delivered this tick.
        stamp: the sensor's timestamp of the frame (s, the source's clock), if known.
        seq: the sensor's sequence number (of the newest patch frame), if known.
        contact_force: ``(2,)`` true total contact force per patch (N), where the source
            knows it (the simulation); ``None`` otherwise (the loop then uses ``|F_t|``).
    """

    values: np.ndarray
    valid: tuple[bool, bool] = BOTH_VALID
    stamp: float | None = None
    seq: int | None = None
    contact_force: np.ndarray | None = None

    def __post_init__(self) -> None:
        if np.shape(self.values) != FRAME_SHAPE:
            raise ShapeError(
                f"a source frame must be {FRAME_SHAPE} (left, right × 301 values), "
                f"got {np.shape(self.values)}"
            )


@dataclass(frozen=True)
class Injection:
    """What the simulated hand does on one patch.

    Attributes:
        motion: class slug of the motion performed (``poke`` for a poke).
        since: loop time it started (s).
        until: loop time the hand is released (s); ``None`` while held.
        poke: the poked cell, for a poke.
    """

    motion: str
    since: float
    until: float | None = None
    poke: int | None = None


@dataclass(frozen=True)
class StreamStats:
    """Counters of a frame stream (network sources), since the source started.

    Attributes:
        received: well-formed datagrams received.
        lost: sequence numbers never received (gaps skipped at playout).
        duplicated: datagrams whose sequence number had already arrived.
        reordered: datagrams that arrived after a newer one and were still played.
        late: datagrams that arrived after their turn had passed (dropped).
        dropped: frames dropped to keep the playout buffer short (bounded latency).
        malformed: datagrams refused (bad magic, version, size, patch, values).
        restarts: times a patch's stream restarted (sequence reset or long silence).
        rate_hz: frames per second received per patch over the last second.
        latency_ms: median sensor timestamp → playout over the last 200 frames (a shared
            clock is assumed: loopback, or PTP/NTP between the driver and this host).
        latency_p95_ms: its 95th percentile.
        last_malformed: why the last refused datagram was refused.
        silent_s: seconds since the last well-formed datagram (``None`` before the first).
    """

    received: int = 0
    lost: int = 0
    duplicated: int = 0
    reordered: int = 0
    late: int = 0
    dropped: int = 0
    malformed: int = 0
    restarts: int = 0
    rate_hz: tuple[float, float] = (0.0, 0.0)
    latency_ms: float | None = None
    latency_p95_ms: float | None = None
    last_malformed: str = ""
    silent_s: float | None = None


@dataclass(frozen=True)
class SourceStatus:
    """What a source is and does, for the snapshot and the page.

    Attributes:
        kind: which source (``sim``, ``replay``, ``udp``, ``bag``).
        name: where its frames come from, as a person reads it (``udp://127.0.0.1:9870``).
        can_inject: whether it can perform motions (only the simulated hand can).
        note: why it cannot, shown beside the disabled injection controls.
        injecting: side → what the hand does there (empty when idle or not a simulation).
        position: ``(frame, of)`` for a recording played back.
        looping: a recording starts again at its end.
        ended: a recording reached its end and is silent (it does not loop).
        stream: the stream's counters (network sources).
    """

    kind: SourceKind
    name: str
    can_inject: bool = False
    note: str = ""
    injecting: dict[str, Injection] | None = None
    position: tuple[int, int] | None = None
    looping: bool = False
    ended: bool = False
    stream: StreamStats | None = None


@runtime_checkable
class FrameSource(Protocol):
    """Anything that yields one skin frame per 100 Hz tick (module docstring)."""

    def begin(self, t: float) -> None:
        """Called at loop time ``t`` before the tick's physics (drive a hand, or nothing)."""

    def read(self, t: float) -> SourceFrame | None:
        """The frame of the tick that just ended, or ``None`` if none arrived."""

    def handle(self, intent: SourceIntent, t: float) -> bool:
        """Apply an injection intent; ``False`` if this source cannot."""

    def status(self) -> SourceStatus:
        """What the source is and does now."""

    def reset(self) -> None:
        """Back to idle (park the hands, rewind a recording)."""

    def close(self) -> None:
        """Release what the source holds (sockets, threads, files); idempotent."""
