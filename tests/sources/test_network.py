"""The UDP source on real loopback sockets, fed by the emulated driver (``sender.send``)."""

import socket
import threading
import time

import numpy as np
import pytest

from smi_console.errors import SourceError
from smi_console.sources.network import UdpConfig, UdpSource, parse_udp
from smi_console.sources.sender import SendConfig, send


def _frames(n: int, seed: int = 0) -> np.ndarray:
    """Distinct recognisable frames: frame k has k / n in every value of column 0."""
    f = np.random.default_rng(seed).random((n, 2, 301)).astype(np.float32)
    f[:, :, 0] = (np.arange(n) / n)[:, None]
    return f


def _played(got: list, n: int) -> list[list[int]]:
    """Per patch, the frame indices played (from the mark in column 0), in play order."""
    return [
        [int(round(f.values[k, 0] * n)) for f in got if f is not None and f.valid[k]]
        for k in range(2)
    ]


def _start_sender(frames, port: int, **cfg):
    report = {}

    def run() -> None:
        report["r"] = send(iter(frames), ("127.0.0.1", port), SendConfig(**cfg))

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th, report


def _consume(source: UdpSource, seconds: float) -> list:
    """Read at 100 Hz, as the live loop does."""
    out, t0 = [], time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < seconds:
        out.append(source.read(k * 0.01))
        k += 1
        time.sleep(max(0.0, t0 + k * 0.01 - time.perf_counter()))
    return out


@pytest.fixture
def source():
    src = UdpSource("127.0.0.1", 0)
    yield src
    src.close()


def test_a_clean_stream_arrives_whole_and_in_order(source: UdpSource) -> None:
    frames = _frames(100)
    th, rep = _start_sender(frames, source.port)
    got = [f for f in _consume(source, 1.6) if f is not None]
    th.join(5)
    st = source.stats()
    assert rep["r"].sent == 200 and st.received == 200
    assert (st.lost, st.duplicated, st.late, st.malformed, st.dropped) == (0, 0, 0, 0, 0)
    assert _played(got, 100) == [list(range(100))] * 2
    for k in range(2):  # bit-exact
        played = np.stack([f.values[k] for f in got if f.valid[k]])
        assert np.array_equal(played, frames[:, k])
    assert st.latency_ms is not None and 0 <= st.latency_ms < 50


def test_loss_and_jitter_are_counted_and_played_in_order(source: UdpSource) -> None:
    frames = _frames(300, seed=1)
    th, rep = _start_sender(frames, source.port, loss=0.05, jitter_ms=20.0, seed=3)
    got = [f for f in _consume(source, 3.6) if f is not None]
    th.join(5)
    st, r = source.stats(), rep["r"]
    assert r.lost > 10  # about 5 % of 600 datagrams
    assert st.received == r.sent
    assert st.reordered > 0  # a 20 ms jitter reorders 10 ms frames
    # every datagram the sender dropped is a gap the playout skipped; a late one too
    assert r.lost <= st.lost <= r.lost + st.late + st.dropped
    for played in _played(got, 300):
        assert played == sorted(set(played))  # played in sequence order, each once
        assert len(played) >= 0.9 * 300


def test_duplicates_are_counted_and_played_once(source: UdpSource) -> None:
    th, rep = _start_sender(_frames(100), source.port, duplicate=0.2, seed=2)
    got = [f for f in _consume(source, 1.6) if f is not None]
    th.join(5)
    st = source.stats()
    assert rep["r"].duplicated > 10 and st.duplicated == rep["r"].duplicated
    assert _played(got, 100) == [list(range(100))] * 2


def test_malformed_datagrams_are_refused_counted_and_said(source: UdpSource) -> None:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for data in (b"hello", b"SMIS" + bytes(40), b"\x00" * 1228):
        sock.sendto(data, ("127.0.0.1", source.port))
    sock.close()
    th, _ = _start_sender(_frames(20), source.port)
    got = [f for f in _consume(source, 0.5) if f is not None]
    th.join(5)
    st = source.stats()
    assert st.malformed == 3 and "magic" in st.last_malformed
    assert _played(got, 20) == [list(range(20))] * 2  # the stream itself is unharmed
    assert source.status().stream.malformed == 3


def test_a_stalled_stream_reads_nothing_then_resumes_on_a_restarted_sender(
    source: UdpSource,
) -> None:
    th, _ = _start_sender(_frames(30), source.port)
    first = _consume(source, 0.5)
    th.join(5)
    assert _played(first, 30) == [list(range(30))] * 2
    silent = _consume(source, 0.7)  # the sender is gone
    assert all(f is None for f in silent)
    assert source.stats().silent_s > 0.5
    th, _ = _start_sender(_frames(40, seed=5), source.port)  # a new driver: seq from 0
    again = [f for f in _consume(source, 0.7) if f is not None]
    th.join(5)
    assert _played(again, 40) == [list(range(40))] * 2
    st = source.stats()
    assert st.restarts == 2 and st.lost == 0  # one per patch; nothing counted lost


def test_one_silent_patch_leaves_the_other_valid(source: UdpSource) -> None:
    from smi_console.sources.wire import encode

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    v = np.full(301, 0.25, np.float32)
    for k in range(5):
        sock.sendto(encode("right", k, time.time_ns(), v), ("127.0.0.1", source.port))
    sock.close()
    time.sleep(0.1)
    got = source.read(0.0)
    assert got.valid == (False, True)
    assert np.all(got.values[0] == 0) and np.all(got.values[1] == 0.25)


def test_a_busy_port_and_a_bad_address_say_what_to_do(source: UdpSource) -> None:
    with pytest.raises(SourceError, match="choose another port"):
        UdpSource("127.0.0.1", source.port)
    with pytest.raises(SourceError, match="udp://HOST:PORT"):
        parse_udp("udp://nohostport")
    with pytest.raises(Exception, match="max_depth"):
        UdpConfig(max_depth=0)


def test_a_burst_is_cut_to_the_buffer_s_depth_without_counting_it_lost(source: UdpSource) -> None:
    frames = _frames(30)
    send(iter(frames), ("127.0.0.1", source.port), SendConfig(rate_hz=5000))
    time.sleep(0.2)  # all 30 arrived while nobody read (a stalled loop)
    got = [f for f in _consume(source, 0.3) if f is not None]
    st = source.stats()
    depth = source.config.max_depth
    assert st.dropped == 2 * (30 - depth) and st.lost == 0
    assert _played(got, 30) == [list(range(30 - depth, 30))] * 2  # the newest, in order


def test_a_driver_restarted_at_once_is_played_at_once(source: UdpSource) -> None:
    to = ("127.0.0.1", source.port)
    th = threading.Thread(target=send, args=(iter(_frames(150)), to), daemon=True)
    th.start()
    first = _consume(source, 1.6)
    th.join(5)
    th = threading.Thread(target=send, args=(iter(_frames(40, seed=3)), to), daemon=True)
    th.start()  # no silence: the new driver's sequence starts again at 0
    again = [f for f in _consume(source, 0.6) if f is not None]
    th.join(5)
    assert _played(first, 150) == [list(range(150))] * 2
    assert _played(again, 40) == [list(range(40))] * 2
    st = source.stats()
    assert st.restarts == 2 and st.duplicated == 0 and st.late == 0
