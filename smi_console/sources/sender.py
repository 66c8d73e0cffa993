"""The patches' driver, emulated: skin frames sent over UDP in the wire protocol.

``smi-console skin-send`` runs :func:`send`: frames from the simulation (the simulated
hands performing motions, physics stepped here) or from a store, at ``rate`` Hz per
patch, with optional loss, jitter and duplication, so that the network source can be
tested and demonstrated without hardware. Each frame is stamped with the time it was
sampled (the nominal tick, ``time.time_ns`` clock), then delayed by the jitter.
"""

from __future__ import annotations

import heapq
import socket
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from smi_console.errors import ConfigError, SourceError
from smi_console.skin.frame import SIDES

from .wire import Encoding, encode


@dataclass(frozen=True)
class SendConfig:
    """How the emulated driver sends.

    Attributes:
        rate_hz: frames per second per patch (the patches' 100 Hz).
        loss: probability that a datagram is not sent (lost).
        jitter_ms: each datagram is delayed by a uniform draw in [0, jitter_ms].
        duplicate: probability that a datagram is sent twice.
        encoding: float32 values in [0, 1], or uint16 raw counts.
        seed: seeds loss, jitter and duplication.
    """

    rate_hz: float = 100.0
    loss: float = 0.0
    jitter_ms: float = 0.0
    duplicate: float = 0.0
    encoding: Encoding = "float32"
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0 < self.rate_hz <= 10_000:
            raise ConfigError(f"rate must lie in (0, 10000] Hz, got {self.rate_hz}")
        for name in ("loss", "duplicate"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ConfigError(f"{name} must lie in [0, 1), got {getattr(self, name)}")
        if not 0.0 <= self.jitter_ms <= 1000.0:
            raise ConfigError(f"jitter must lie in [0, 1000] ms, got {self.jitter_ms}")


@dataclass
class SendReport:
    """What :func:`send` did."""

    frames: int = 0  # skin frames taken from the producer (both patches)
    sent: int = 0  # datagrams sent (duplicates included)
    lost: int = 0  # datagrams deliberately not sent
    duplicated: int = 0  # datagrams sent twice
    seconds: float = 0.0  # wall time


def parse_target(address: str) -> tuple[str, int]:
    """``udp://HOST:PORT`` → ``(host, port)``."""
    from .network import parse_udp

    host, port = parse_udp(address)
    if port == 0:
        raise SourceError(f"{address!r}: give the receiver's port")
    return host, port


def send(
    frames: Iterator[np.ndarray],
    to: tuple[str, int],
    config: SendConfig | None = None,
    *,
    seconds: float | None = None,
    stop: threading.Event | None = None,
    on_frame: Callable[[int], None] | None = None,
) -> SendReport:
    """Send ``(2, 301)`` frames to ``to`` at the configured rate until the producer ends,
    ``seconds`` pass or ``stop`` is set."""
    cfg = config or SendConfig()
    rng = np.random.default_rng(cfg.seed)
    period_ns = int(round(1e9 / cfg.rate_hz))
    report = SendReport()
    queue: list[tuple[int, int, bytes]] = []  # (due ns, order, datagram)
    order = 0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    ahead = next(frames, None)  # builds the producer (a scene, a store) before the clock
    start = time.time_ns()
    end = None if seconds is None else start + int(seconds * 1e9)
    next_tick = start
    seq = 0
    exhausted = False
    try:
        while True:
            now = time.time_ns()
            if stop is not None and stop.is_set():
                break
            if not exhausted and now >= next_tick and (end is None or next_tick < end):
                frame, ahead = ahead, None
                if frame is None:
                    frame = next(frames, None)
                if frame is None:
                    exhausted = True
                else:
                    report.frames += 1
                    order = _enqueue(
                        queue,
                        order,
                        frame,
                        seq=seq,
                        tick_ns=next_tick,
                        cfg=cfg,
                        rng=rng,
                        report=report,
                    )
                    seq += 1
                    if on_frame is not None:
                        on_frame(report.frames)
                next_tick += period_ns
                if now - next_tick > 5 * period_ns:  # behind (a stall): skip, do not burst
                    next_tick = now
            while queue and queue[0][0] <= now:
                sock.sendto(heapq.heappop(queue)[2], to)
                report.sent += 1
            if (exhausted or (end is not None and next_tick >= end)) and not queue:
                break
            wake = min([next_tick] + ([queue[0][0]] if queue else []))
            time.sleep(max(0.0, (wake - time.time_ns()) / 1e9))
    finally:
        sock.close()
    report.seconds = (time.time_ns() - start) / 1e9
    return report


def _enqueue(
    queue: list[tuple[int, int, bytes]],
    order: int,
    frame: np.ndarray,
    *,
    seq: int,
    tick_ns: int,
    cfg: SendConfig,
    rng: np.random.Generator,
    report: SendReport,
) -> int:
    """Schedule both patches' datagrams of one frame (lost, duplicated, jittered)."""
    for k, side in enumerate(SIDES):
        data = encode(side, seq, tick_ns, frame[k], encoding=cfg.encoding)
        if cfg.loss and rng.random() < cfg.loss:
            report.lost += 1
            continue
        copies = 2 if cfg.duplicate and rng.random() < cfg.duplicate else 1
        report.duplicated += copies - 1
        for _ in range(copies):
            delay = int(rng.uniform(0, cfg.jitter_ms) * 1e6) if cfg.jitter_ms else 0
            heapq.heappush(queue, (tick_ns + delay, order, data))
            order += 1
    return order


def recorded_frames(path: str, *, loop: bool = True) -> Iterator[np.ndarray]:
    """A store's trajectories (each patch playing its own lane) or a ``.npy`` of
    ``(T, 2, 301)`` frames, as ``(2, 301)`` frames."""
    from .replay import open_replay

    frames = open_replay(path).frames
    while True:
        yield from frames
        if not loop:
            return


def sim_frames(
    *,
    support: str = "elastomer",
    seed: int = 0,
    motions: tuple[str, ...] = (),
    every_s: float = 4.0,
    duration_s: float = 3.0,
) -> Iterator[np.ndarray]:
    """Frames of the simulated patches, the hands performing ``motions`` in turn (every
    ``every_s`` seconds, each for ``duration_s``; all classes but no-touch if empty),
    alternating left, right and both patches."""
    from smi_console.classes import CLASS_SLUGS, NO_TOUCH

    from .intents import Inject
    from .sim import SimSource, build_teleop_scene

    scene = build_teleop_scene(support, seed=seed)
    source = SimSource(scene, seed=seed)
    cycle = motions or tuple(c for c in CLASS_SLUGS if c != NO_TOUCH)
    sides: tuple[tuple[str, ...], ...] = (("right",), ("left",), ("left", "right"))
    spf = scene.config.steps_per_frame
    k = 0
    next_motion = 1.0
    while True:
        t = scene.time
        if t >= next_motion:
            motion = cycle[k % len(cycle)]
            source.handle(Inject(sides[k % len(sides)], motion, duration_s=duration_s), t)
            k += 1
            next_motion = t + every_s
        source.begin(t)
        scene.step(spf)
        yield source.read(scene.time).values
