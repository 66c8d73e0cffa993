"""Skin frames over UDP from the patches' driver (the wire protocol of :mod:`.wire`).

A receiver thread decodes datagrams into one playout buffer per patch; the live loop's
:meth:`UdpSource.read` takes one frame per patch per tick. The buffer is a small jitter
buffer: the next expected sequence number is played when it is there; when it is
missing, the buffer waits up to ``playout_delay_s`` for it (a reordered datagram) and
then skips it (lost). Frames beyond ``max_depth`` are dropped oldest first, and a queue
that stood for a whole second is drained to one frame, so neither a burst nor a slow
start builds lasting latency. Every fault is counted (:class:`~.base.StreamStats`): lost,
duplicated, reordered, late (arrived after its turn), dropped and malformed datagrams,
and restarts (a sender that restarts its sequence, or a silence over ``resync_s``).

When the stream stalls, :meth:`read` returns ``None`` and the safety layer's watchdog
stops the robot; when it resumes, the lanes resynchronise on the new sequence numbers.
"""

from __future__ import annotations

import socket
import threading
import time
from collections import deque
from dataclasses import dataclass
from urllib.parse import urlsplit

import numpy as np

from smi_console.errors import ConfigError, InvalidFrameError, SourceError
from smi_console.skin.frame import FRAME_WIDTH, SIDES
from smi_console.worker import Worker

from .base import SourceFrame, SourceStatus, StreamStats
from .intents import SourceIntent
from .wire import MAX_DATAGRAM, PatchFrame, decode

CANNOT_INJECT = (
    "frames come from the skin's driver over UDP: the simulated hand cannot touch a real patch"
)
_LATENCIES = 200  # playout latencies kept per patch (for the median and p95)


@dataclass(frozen=True)
class UdpConfig:
    """How the network source buffers and checks the stream.

    Every number is an engineering assumption (none comes from a measured patch driver),
    chosen against the watchdog's 100 ms: together they keep a frame's playout within it.

    Attributes:
        playout_delay_s: how long a missing frame is waited for before it is skipped (a
            20 ms jitter reorders 100 Hz frames; 30 ms covers it).
        max_depth: frames buffered per patch beyond which the oldest are dropped (80 ms).
        resync_s: a patch silent this long starts its sequence afresh when it resumes.
        max_jump: a sequence jump larger than this (either way) is a sender restart.
        restart_back: so is a jump back by more than this (1 s of frames: a driver
            restarted from 0 within ``resync_s``; a datagram this late is no reordering).
        drain_every: every this many ticks, frames that waited the whole time (a standing
            queue) are dropped but one, so the latency returns to one frame plus jitter.
        recv_buffer: the socket's receive buffer (bytes).
    """

    playout_delay_s: float = 0.03
    max_depth: int = 8
    resync_s: float = 0.5
    max_jump: int = 10_000
    restart_back: int = 100
    drain_every: int = 100
    recv_buffer: int = 1 << 20

    def __post_init__(self) -> None:
        if self.playout_delay_s < 0 or self.resync_s <= 0:
            raise ConfigError("playout_delay_s must be >= 0 and resync_s > 0")
        if self.max_depth < 1 or self.max_jump < 1 or self.restart_back < self.max_depth:
            raise ConfigError("max_depth and max_jump must be >= 1, restart_back >= max_depth")


def parse_udp(address: str) -> tuple[str, int]:
    """``udp://HOST:PORT`` → ``(host, port)`` (port 0: any free port)."""
    parts = urlsplit(address)
    if parts.scheme != "udp" or not parts.hostname or parts.port is None:
        raise SourceError(f"{address!r}: expected udp://HOST:PORT, e.g. udp://127.0.0.1:9870")
    return parts.hostname, parts.port


def _ahead(a: int, b: int) -> int:
    """``a - b`` for uint32 sequence numbers that wrap (positive: ``a`` is newer)."""
    d = (a - b) & 0xFFFFFFFF
    return d - (1 << 32) if d >= 1 << 31 else d


@dataclass
class _Pending:
    stamp_ns: int  # the driver's timestamp
    arrival_ns: int  # monotonic clock (waits, silence, rate)
    valid: bool
    values: np.ndarray


class _Lane:
    """One patch's playout buffer and counters (the caller holds the source's lock)."""

    def __init__(self, config: UdpConfig) -> None:
        self.cfg = config
        self.pending: dict[int, _Pending] = {}
        self.next: int | None = None  # next sequence number to play
        self.newest: int | None = None  # newest sequence number received
        self.played: deque[int] = deque(maxlen=512)
        self.last_arrival: int | None = None
        self.last_values = np.zeros(FRAME_WIDTH, np.float32)
        self.arrivals: deque[int] = deque()
        self.latency_ms: deque[float] = deque(maxlen=_LATENCIES)
        self._low = 1 << 30  # fewest frames left waiting after a take, this second
        self._takes = 0
        self.counts = dict.fromkeys(
            ("received", "lost", "duplicated", "reordered", "late", "dropped", "restarts"), 0
        )

    def _restart(self) -> None:
        if self.next is not None:
            self.counts["restarts"] += 1
        self.pending.clear()
        self.played.clear()
        self.next = self.newest = None

    def arrive(self, pf: PatchFrame, now: int) -> None:
        c = self.counts
        silent = self.last_arrival is not None and now - self.last_arrival > self.cfg.resync_s * 1e9
        d = None if self.next is None else _ahead(pf.seq, self.next)
        jump = d is not None and (abs(d) > self.cfg.max_jump or d < -self.cfg.restart_back)
        if silent or jump:
            self._restart()
        self.last_arrival = now
        c["received"] += 1
        self.arrivals.append(now)
        while self.arrivals and now - self.arrivals[0] > 1e9:
            self.arrivals.popleft()
        if self.next is None:
            self.next = pf.seq
        if pf.seq in self.pending or pf.seq in self.played:
            c["duplicated"] += 1
            return
        if _ahead(pf.seq, self.next) < 0:
            c["late"] += 1
            return
        if self.newest is not None and _ahead(pf.seq, self.newest) < 0:
            c["reordered"] += 1
        else:
            self.newest = pf.seq
        self.pending[pf.seq] = _Pending(pf.stamp_ns, now, pf.valid, pf.values)

    def take(self, now: int, wall_ns: int) -> tuple[int, _Pending] | None:
        """The frame to play this tick, or ``None`` (nothing, or waiting for a gap).

        ``now`` is the monotonic clock (the waits), ``wall_ns`` the wall clock the driver's
        timestamps are compared with (the latency).
        """
        if not self.pending or self.next is None:
            return None
        nxt = self.next
        order = sorted(self.pending, key=lambda s: _ahead(s, nxt))
        if len(order) > self.cfg.max_depth:  # a burst: drop the oldest, play on from the rest
            cut = len(order) - self.cfg.max_depth
            for seq in order[:cut]:
                del self.pending[seq]
                self.played.append(seq)
            self.counts["dropped"] += cut
            order = order[cut:]
            self.counts["lost"] += _ahead(order[0], nxt) - cut  # gaps among the dropped
            self.next = nxt = order[0]
        first = order[0]
        gap = _ahead(first, nxt)
        if gap > 0:
            waited = now - self.pending[first].arrival_ns
            if waited < self.cfg.playout_delay_s * 1e9:
                return None  # the missing frame may still come (reordered)
            self.counts["lost"] += gap
        entry = self.pending.pop(first)
        self.next = (first + 1) & 0xFFFFFFFF
        self.played.append(first)
        self.last_values = entry.values
        self.latency_ms.append((wall_ns - entry.stamp_ns) / 1e6)
        self._drain()
        return first, entry

    def _drain(self) -> None:
        """Once a second: frames that waited the whole second are surplus (a standing
        queue after a burst or a start) and only add latency; drop them, oldest first."""
        self._low = min(self._low, len(self.pending))
        self._takes += 1
        if self._takes < self.cfg.drain_every:
            return
        surplus = self._low - 1  # keep one frame in hand against jitter
        if surplus > 0 and self.next is not None:
            nxt = self.next
            for seq in sorted(self.pending, key=lambda q: _ahead(q, nxt))[:surplus]:
                del self.pending[seq]
                self.played.append(seq)
                self.counts["dropped"] += 1
            rest = sorted(self.pending, key=lambda q: _ahead(q, nxt))
            self.next = rest[0] if rest else self.next
        self._low, self._takes = 1 << 30, 0


class UdpSource:
    """Frames from ``udp://HOST:PORT`` (module docstring); binds on construction.

    Args:
        host: address to bind (``127.0.0.1`` for loopback, ``0.0.0.0`` for any interface).
        port: UDP port (0: a free one; read :attr:`port`).
        config: buffering and resynchronisation.

    Waits, silences and rates use the monotonic clock (a wall-clock step must not stall
    or restart a lane); the latency compares the driver's timestamps with the wall clock.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 9870,
        config: UdpConfig | None = None,
    ) -> None:
        self.config = cfg = config or UdpConfig()
        self._clock = time.monotonic_ns
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, cfg.recv_buffer)
            self._sock.bind((host, port))
        except OSError as exc:
            self._sock.close()
            raise SourceError(
                f"cannot listen on udp://{host}:{port} ({exc.strerror or exc}); "
                "choose another port or stop what uses it"
            ) from exc
        self._sock.settimeout(0.1)
        self.host, self.port = self._sock.getsockname()[:2]
        self._lock = threading.Lock()
        self._lanes = [_Lane(cfg) for _ in SIDES]
        self.malformed = 0
        self.last_malformed = ""
        self._status: tuple[int, SourceStatus] | None = None
        self._worker = Worker("smi-udp", self._receive)
        self._worker.start()

    @property
    def address(self) -> str:
        """Where it listens, ``udp://HOST:PORT``."""
        return f"udp://{self.host}:{self.port}"

    def _receive(self, stop: threading.Event) -> None:
        while not stop.is_set():
            try:
                data = self._sock.recv(MAX_DATAGRAM + 64)
            except TimeoutError:
                continue
            except OSError:
                if stop.is_set():
                    return
                continue
            now = self._clock()
            try:
                pf = decode(data)
            except InvalidFrameError as exc:
                with self._lock:
                    self.malformed += 1
                    self.last_malformed = str(exc)
                continue
            with self._lock:
                self._lanes[SIDES.index(pf.side)].arrive(pf, now)

    # -- the protocol --------------------------------------------------------------------
    def begin(self, t: float) -> None:
        """Nothing to drive."""

    def read(self, t: float) -> SourceFrame | None:
        """One frame per patch from its playout buffer; ``None`` when neither has one."""
        now, wall = self._clock(), time.time_ns()
        with self._lock:
            taken = [lane.take(now, wall) for lane in self._lanes]
            values = np.stack([lane.last_values for lane in self._lanes])
        if all(x is None for x in taken):
            return None
        valid = tuple(x is not None and x[1].valid for x in taken)
        newest = max((x for x in taken if x is not None), key=lambda x: x[1].stamp_ns)
        return SourceFrame(
            values,
            (valid[0], valid[1]),
            stamp=newest[1].stamp_ns / 1e9,
            seq=newest[0],
        )

    def handle(self, intent: SourceIntent, t: float) -> bool:
        """A real patch cannot be touched by the simulated hand."""
        return False

    def stats(self) -> StreamStats:
        """The stream's counters (both patches summed; rates per patch)."""
        now = self._clock()
        with self._lock:
            lanes = self._lanes
            total = {k: sum(lane.counts[k] for lane in lanes) for k in lanes[0].counts}
            lat = np.concatenate([np.asarray(lane.latency_ms) for lane in lanes])
            rates = tuple(float(sum(1 for a in lane.arrivals if now - a <= 1e9)) for lane in lanes)
            last = [lane.last_arrival for lane in lanes if lane.last_arrival is not None]
            malformed, why = self.malformed, self.last_malformed
        return StreamStats(
            **total,
            malformed=malformed,
            rate_hz=(rates[0], rates[1]),
            latency_ms=float(np.median(lat)) if lat.size else None,
            latency_p95_ms=float(np.percentile(lat, 95)) if lat.size else None,
            last_malformed=why,
            silent_s=(now - max(last)) / 1e9 if last else None,
        )

    def status(self) -> SourceStatus:
        """The address and the stream's counters (recounted at most every 0.1 s: the
        loop asks every tick)."""
        now = self._clock()
        if self._status is None or now - self._status[0] >= 1e8:
            status = SourceStatus(
                kind="udp", name=self.address, note=CANNOT_INJECT, stream=self.stats()
            )
            self._status = (now, status)
        return self._status[1]

    def reset(self) -> None:
        """Forget the buffered frames (the counters stay)."""
        with self._lock:
            for lane in self._lanes:
                lane.pending.clear()
                lane.next = lane.newest = None

    def close(self) -> None:
        """Stop the receiver and close the socket."""
        self._worker.stop()
        self._sock.close()
