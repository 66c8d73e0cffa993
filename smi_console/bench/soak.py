"""The console's soak (``smi-console bench console --minutes M``): memory, real time and
dropped frames over minutes of use.

For ``M`` minutes a console with the simulated robot serves ``--clients`` websocket
clients (each with a connection to ``/api/stream`` and one to ``/viser/ws``, reading
everything), the operator's hand performs a random motion on a random patch (or both)
every ``--inject-every`` seconds, and a retrain runs in the console's own job runner
(restarted when it ends). Reported:

- the server process's RSS after the warm-up and at the end, and its growth;
- the live loop's real-time factor over the whole soak and its worst minute;
- dropped stream frames: periods of the stream clock (``stream_hz``) without a message,
  counted by every stream client, and the largest gap it saw between two messages (the
  clients run in a process of their own, as a browser would);
- the retrain's epochs, and whether it reported waiting for CPU.

The baseline is the same console, measured the same way, for the first
``--baseline-s`` seconds without clients, injections or a retrain.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from smi_console.bench.console import RTF_TARGET  # the live loop's real-time factor

RSS_GROWTH_TARGET = 0.10  # at most this growth of the server's RSS over the soak
WARMUP_S = 5.0  # clients connected and the retrain started before the first RSS reading


def rss_mb() -> float:
    """Resident memory of this process (MB), from ``/proc/self/status``."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


@dataclass
class _StreamCount:
    """What one ``/api/stream`` client saw."""

    received: int = 0
    gaps_s: list[float] = field(default_factory=list)
    last: float | None = None


def _read_stream(conn: Any, c: _StreamCount, stop: threading.Event) -> None:
    while not stop.is_set():
        try:
            text = conn.recv(timeout=0.5)
        except TimeoutError:
            continue
        except Exception:
            return
        now = time.monotonic()
        json.loads(text)  # a client parses what it gets
        if c.last is not None:
            c.gaps_s.append(now - c.last)
        c.received, c.last = c.received + 1, now


def _read_viser(conn: Any, counts: list[int], k: int, stop: threading.Event) -> None:
    while not stop.is_set():
        try:
            conn.recv(timeout=0.5)
        except TimeoutError:
            continue
        except Exception:
            return
        counts[k] += 1


def _clients_main(port: int, n: int, pipe: Any) -> None:
    """The clients' process: connect, count from "reset" until "stop", send the counts."""
    import viser
    from websockets.sync.client import connect

    stop = threading.Event()
    streams = [_StreamCount() for _ in range(n)]
    viser_messages = [0] * n
    conns: list[Any] = []
    threads: list[threading.Thread] = []
    proto = [f"viser-v{viser.__version__}"]
    for k in range(n):
        s = connect(f"ws://127.0.0.1:{port}/api/stream")
        v = connect(f"ws://127.0.0.1:{port}/viser/ws", subprotocols=proto, max_size=None)
        conns += [s, v]
        threads.append(threading.Thread(target=_read_stream, args=(s, streams[k], stop)))
        threads.append(threading.Thread(target=_read_viser, args=(v, viser_messages, k, stop)))
    for t in threads:
        t.daemon = True
        t.start()
    pipe.send("connected")
    while (msg := pipe.recv()) != "stop":
        if msg == "reset":
            for c in streams:
                c.received, c.gaps_s, c.last = 0, [], None
            viser_messages[:] = [0] * n
    stop.set()
    for c in conns:
        c.close()
    for t in threads:
        t.join(timeout=2)
    pipe.send(
        {
            "received": [c.received for c in streams],
            "largest gap": [max(c.gaps_s, default=float("nan")) for c in streams],
            "viser": list(viser_messages),
        }
    )


class StreamClients:
    """``n`` protocol-level clients in a process of their own (so that their parsing does
    not share the server's interpreter lock): a stream and a viser connection each, read
    fully.

    Args:
        port: the console's HTTP port (loopback).
        n: how many clients.
    """

    def __init__(self, port: int, n: int) -> None:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self._pipe, child = ctx.Pipe()
        self._proc = ctx.Process(target=_clients_main, args=(port, n, child), daemon=True)
        self._proc.start()
        if not self._pipe.poll(60) or self._pipe.recv() != "connected":
            self._proc.kill()
            raise RuntimeError("the soak's clients did not connect within 60 s")
        self.counts: dict[str, list] = {}

    def reset(self) -> None:
        """Start counting from now (after the warm-up)."""
        self._pipe.send("reset")

    def close(self) -> dict[str, list]:
        """Stop, close every connection; the counts since :meth:`reset`."""
        if not self.counts:
            self._pipe.send("stop")
            self.counts = self._pipe.recv() if self._pipe.poll(30) else {}
            self._proc.join(timeout=10)
        return self.counts


def _inject_random(console: Any, rng: np.random.Generator, duration_s: float) -> None:
    from smi_console.classes import CLASS_SLUGS, NO_TOUCH
    from smi_console.server import live

    motions = [c for c in CLASS_SLUGS if c != NO_TOUCH]
    motion = str(rng.choice(motions))
    sides = (("left",), ("right",), ("left", "right"))[int(rng.integers(3))]
    console.state.loop.submit(live.Inject(sides=sides, motion=motion, duration_s=duration_s))


def _loop_time(console: Any) -> float:
    return float(console.state.loop.snapshot().t)


def _rtf_window(console: Any, seconds: float) -> float:
    s0, w0 = _loop_time(console), time.perf_counter()
    time.sleep(seconds)
    return (_loop_time(console) - s0) / (time.perf_counter() - w0)


class _Retrains:
    """Keeps a retrain running and counts its epochs, restarts and waiting reports."""

    def __init__(self, console: Any, start: Any, tmp: Path) -> None:
        self.console, self._start, self.tmp = console, start, tmp
        self.epochs = self.restarts = self.waiting = 0
        self._last = 0
        start(console, tmp)

    def poll(self) -> None:
        st = self.console.state.jobs.summary()
        self.waiting += bool(st.get("waiting"))
        epoch = int(st.get("epoch") or 0)
        if st["state"] == "running":
            self.epochs += max(0, epoch - self._last)
            self._last = epoch
            return
        self.restarts, self._last = self.restarts + 1, 0  # ended (done or failed): again
        self._start(self.console, self.tmp)

    def child_cpu_s(self) -> float | None:
        from smi_console.server.procinfo import process_cpu_s

        pid = self.console.state.jobs.pid
        return None if pid is None else process_cpu_s(pid)


def _run_soak(
    console: Any, seconds: float, inject_every_s: float, retrains: _Retrains | None, seed: int
) -> dict[str, Any]:
    """Inject, poll the retrain and sample the loop's time for ``seconds``."""
    from smi_console.bench.console import loop_stats
    from smi_console.bench.threads import thread_cpu, thread_groups

    rng = np.random.default_rng(seed)
    cpu0 = thread_cpu()
    lost0, _, child0 = loop_stats(console.state.loop)
    s_start, w_start = _loop_time(console), time.perf_counter()
    minute_rtf: list[float] = []
    m_s, m_w = s_start, w_start
    next_inject, n_injected = time.monotonic(), 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if time.monotonic() >= next_inject:
            _inject_random(console, rng, max(0.5, 0.8 * inject_every_s))
            n_injected += 1
            next_inject += inject_every_s
        if retrains is not None:
            retrains.poll()
        w = time.perf_counter()
        if w - m_w >= 60.0:
            s = _loop_time(console)
            minute_rtf.append((s - m_s) / (w - m_w))
            m_s, m_w = s, w
        time.sleep(0.25)
    wall = time.perf_counter() - w_start
    s_end = _loop_time(console)
    rtf = (s_end - s_start) / wall
    if time.perf_counter() - m_w >= 30.0:  # the last part of a minute counts if it is half
        minute_rtf.append((s_end - m_s) / (time.perf_counter() - m_w))
    cpu1 = thread_cpu()
    threads = {
        f"{name} CPU % of a core": 100.0 * sum(cpu1.get(i, 0) - cpu0.get(i, 0) for i in ids) / wall
        for name, ids in thread_groups().items()
    }
    threads["server process CPU % of a core"] = (
        100.0 * (sum(cpu1.values()) - sum(cpu0.values())) / wall
    )
    lost1, stages, child1 = loop_stats(console.state.loop)
    if child0 is not None and child1 is not None:
        threads["live loop process CPU % of a core"] = 100.0 * (child1 - child0) / wall
    return {
        "wall": wall,
        "rtf": rtf,
        "worst": min(minute_rtf, default=rtf),
        "n": n_injected,
        "threads": threads,
        "stages": stages,
        "lost": lost1 - lost0,
    }


def soak(
    console: Any,
    *,
    minutes: float,
    clients: int,
    inject_every_s: float,
    retrain: bool,
    baseline_s: float,
    start_retrain: Any,
    tmp: Path,
    seed: int = 0,
) -> dict[str, Any]:
    """Run the soak on a started ``console`` (see the module docstring)."""
    out: dict[str, Any] = {
        "minutes": minutes,
        "clients": f"{clients} (a stream and a viser connection each)",
        "injections": f"a random motion every {inject_every_s:g} s",
        "retrain": "running throughout" if retrain else "off",
    }
    time.sleep(2.0)  # the loop settles after start-up
    out["baseline (no clients, no injections)"] = {
        "loop real-time factor": _rtf_window(console, baseline_s),
        "server RSS (MB)": rss_mb(),
    }
    conns = StreamClients(console.port, clients)
    retrains = _Retrains(console, start_retrain, tmp) if retrain else None
    try:
        time.sleep(WARMUP_S)
        conns.reset()
        rss0 = rss_mb()
        r = _run_soak(console, 60.0 * minutes, inject_every_s, retrains, seed)
        rss1 = rss_mb()
    finally:
        counts = conns.close()
    expected = float(console.state.config.stream_hz) * r["wall"]
    received = counts.get("received", [])
    # (one message either way is the window's edges, not a drop)
    dropped = [max(0, int(expected - got - 1)) for got in received]
    growth, worst = rss1 / rss0 - 1.0, max(dropped, default=0)
    out["soak"] = {
        "wall (s)": r["wall"],
        "server RSS at start (MB)": rss0,
        "server RSS at end (MB)": rss1,
        "RSS growth": growth,
        "loop real-time factor": r["rtf"],
        "loop real-time factor, worst minute": r["worst"],
        "loop lag dropped after stalls over 0.1 s (s)": r["lost"],
        "stream messages expected per client": expected,
        "stream messages received per client": received,
        "dropped stream frames per client": dropped,
        "largest gap between stream messages (s)": counts.get("largest gap", []),
        "viser messages per client": counts.get("viser", []),
        "motions injected": r["n"],
        "server threads": r["threads"],
        "loop stages, median ms over the last 20 s": r["stages"],
    }
    if retrains is not None:
        out["soak"] |= {
            "retrain epochs": retrains.epochs,
            "retrains restarted": retrains.restarts,
            "retrain reported waiting for CPU (polls)": retrains.waiting,
            "training process CPU (s)": retrains.child_cpu_s(),
        }
    rtf = r["rtf"]
    out["verdicts"] = {
        f"RSS growth <= {RSS_GROWTH_TARGET:.0%}": (
            f"{'pass' if growth <= RSS_GROWTH_TARGET else 'FAIL'} ({growth:+.1%})"
        ),
        f"RTF >= {RTF_TARGET:g}": f"{'pass' if rtf >= RTF_TARGET else 'FAIL'} ({rtf:.3f})",
        "no dropped stream frames": f"{'pass' if worst == 0 else 'FAIL'} (worst client {worst})",
    }
    return out
