"""``smi-console bench console``: server CPU of the visual updates and the loop's real-time
factor, without clients, with one and with three clients, and while a retrain runs; the
simulated hand holds a twist on both patches throughout, so every heatmap frame changes.

Clients are real headless Chromium pages of the console (``--client-kind browser``, the
default when Debian's chromium is installed) or protocol-level clients that receive the
same websocket traffic without rendering (``--client-kind ws``: one connection to
``/api/stream`` and one to ``/viser/ws`` each). CPU is read per thread from ``/proc`` (Linux), so
the browser's own rendering is not counted; ``heatmaps`` is the publisher thread's CPU in
the heatmap update (colour mapping and message queueing) and ``viser server`` the thread
that encodes and sends viser's messages.

With ``--minutes M`` it soaks instead (:mod:`smi_console.bench.soak`): ``--clients N``
websocket clients, a motion every ``--inject-every`` seconds and a retrain, for M minutes.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from smi_console.bench.threads import thread_cpu, thread_groups
from smi_console.errors import ConfigError

if TYPE_CHECKING:  # (the CLI imports this module at parser time: no server imports here)
    from smi_console.server.adapter import TeleopLoopAdapter
    from smi_console.server.loop_process import ProcessLoop

CHROMIUM = "/usr/bin/chromium"
BROWSER_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seconds", type=float, default=10.0, help="measuring window per phase")
    p.add_argument(
        "--client-kind",
        choices=("auto", "browser", "ws"),
        default="auto",
        help="browser: headless Chromium pages; ws: websocket clients without rendering",
    )
    p.add_argument("--no-retrain", action="store_true", help="skip the phase with a retrain")
    p.add_argument(
        "--minutes",
        type=float,
        default=None,
        help="soak instead: this many minutes of clients, injections and a retrain "
        "(RSS growth, real-time factor, dropped stream frames)",
    )
    p.add_argument("--clients", type=int, default=3, help="soak: websocket clients")
    p.add_argument(
        "--inject-every", type=float, default=3.0, help="soak: seconds between injected motions"
    )
    p.add_argument(
        "--loop",
        choices=("process", "thread"),
        default="process",
        help="where the console's live loop runs (process: the console's default; thread: "
        "in the server's process, as before)",
    )
    p.add_argument(
        "--gil-switch-ms",
        type=float,
        default=None,
        help="soak: the interpreter's thread switch interval (default: Python's 5 ms)",
    )


class _WsClients:
    """Websocket clients of the stream and of viser that read everything sent."""

    def __init__(self, console: Any, n: int) -> None:
        import viser
        from websockets.sync.client import connect

        self._stop = threading.Event()
        self._conns = []
        self.received = 0
        http = f"ws://127.0.0.1:{console.port}/api/stream"
        vis = f"ws://127.0.0.1:{console.port}/viser/ws"  # through the relay, as pages do
        for _ in range(n):
            self._conns.append(connect(http))
            self._conns.append(connect(vis, subprotocols=[f"viser-v{viser.__version__}"]))
        self._threads = [
            threading.Thread(target=self._read, args=(c,), daemon=True) for c in self._conns
        ]
        for t in self._threads:
            t.start()

    def _read(self, conn: Any) -> None:
        while not self._stop.is_set():
            try:
                conn.recv(timeout=0.5)
                self.received += 1
            except TimeoutError:
                continue
            except Exception:
                return

    def close(self) -> None:
        self._stop.set()
        for c in self._conns:
            c.close()
        for t in self._threads:
            t.join(timeout=2)


class _BrowserClients:
    """``n`` headless Chromium pages of the console."""

    def __init__(self, console: Any, n: int) -> None:
        from playwright.sync_api import sync_playwright

        self._pw = sync_playwright().start()
        self._browser = self._pw.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        self._pages = []
        for _ in range(n):
            page = self._browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto(console.url)
            page.wait_for_selector("body[data-ready='1']", timeout=60_000)
            self._pages.append(page)

    def close(self) -> None:
        self._browser.close()
        self._pw.stop()


def loop_stats(
    loop: TeleopLoopAdapter | ProcessLoop,
) -> tuple[float, dict[str, float], float | None]:
    """The live loop's dropped lag (s), its stage medians (ms) and, in a process of its
    own, that process's CPU seconds; whether it runs on a thread or in a child."""
    from smi_console.server.procinfo import process_cpu_s

    stages = {k: round(v["p50_ms"], 3) for k, v in loop.stages.items()}
    return loop.lost_s, stages, None if loop.pid is None else process_cpu_s(loop.pid)


def _measure(console: Any, seconds: float) -> dict[str, float]:
    loop = console.state.loop
    view = console.scene_view
    lost0, _, child0 = loop_stats(loop)
    s0, w0, c0 = loop.snapshot().t, time.perf_counter(), thread_cpu()
    h0, p0 = view.cpu_s["heat"], view.cpu_s["pose"]
    n0 = dict(view.updates)
    time.sleep(seconds)
    s1, w1, c1 = loop.snapshot().t, time.perf_counter(), thread_cpu()
    wall = w1 - w0
    out = {"loop real-time factor": (s1 - s0) / wall}
    lost1, _, child1 = loop_stats(loop)
    out["loop lag dropped (s)"] = lost1 - lost0
    if child0 is not None and child1 is not None:
        out["live loop process CPU % of a core"] = 100.0 * (child1 - child0) / wall
    for name, ids in thread_groups().items():
        cpu = sum(c1.get(i, 0.0) - c0.get(i, 0.0) for i in ids)
        out[f"{name} CPU % of a core"] = 100.0 * cpu / wall
    out["heatmaps CPU % of a core"] = 100.0 * (view.cpu_s["heat"] - h0) / wall
    out["poses CPU % of a core"] = 100.0 * (view.cpu_s["pose"] - p0) / wall
    out["heatmap updates /s"] = (view.updates["heat"] - n0["heat"]) / wall
    out["pose updates /s"] = (view.updates["pose"] - n0["pose"]) / wall
    out["process CPU % of a core"] = 100.0 * (sum(c1.values()) - sum(c0.values())) / wall
    return out


def _start_retrain(console: Any, tmp: Path) -> None:
    """A retrain on a small synthetic store (the console's own job runner)."""
    import numpy as np

    from smi_console.data.meta import TrajectoryMeta
    from smi_console.skin.frame import FRAME_WIDTH, TRAJECTORY_STEPS

    if not console.state.dataset.list():  # filled once: a restarted retrain trains on it again
        rng = np.random.default_rng(0)
        items = []
        for label in ("push", "pull", "no-touch"):
            for k in range(6):
                x = rng.uniform(0, 1, (TRAJECTORY_STEPS, FRAME_WIDTH)).astype(np.float32)
                items.append((x, TrajectoryMeta(label=label, side="right", seed=k)))
        console.state.dataset.call(lambda s: s.append_many(items))
    console.state.jobs.start(
        console.state.dataset.directory,
        {"epochs": 1000, "base_model": None},  # the console's threads (retrain_threads)
        data_hash="bench",
    )


HEAT_TARGET_PCT = 5.0  # heatmaps: at most this % of a core at 30 Hz
RTF_TARGET = 0.95  # the loop's real-time factor while a retrain runs
HELD_MOTION = "grab-clock"  # a twist repeated on both patches: every cell keeps changing


def _hold_injection(console: Any) -> None:
    """Keep the simulated hand moving on both patches, so the heatmaps change every frame."""
    from smi_console.server import live

    console.state.loop.submit(
        live.Inject(sides=("left", "right"), motion=HELD_MOTION, duration_s=3.75, hold=True)
    )


def _verdicts(result: dict[str, Any]) -> dict[str, str]:
    out = {}
    for phase, r in result.items():
        if not isinstance(r, dict) or "heatmaps CPU % of a core" not in r:
            continue
        heat = r["heatmaps CPU % of a core"]
        ok = heat <= HEAT_TARGET_PCT
        out[f"{phase}: heatmaps <= {HEAT_TARGET_PCT:g} %"] = (
            f"{'pass' if ok else 'FAIL'} ({heat:.2f} %, {r['heatmap updates /s']:.1f} updates/s over both patches)"
        )
        if "retrain epochs in the window" in r:
            rtf = r["loop real-time factor"]
            epochs = r["retrain epochs in the window"]
            if epochs > 0:
                verdict = "pass" if rtf >= RTF_TARGET else "FAIL"
                out[f"{phase}: RTF >= {RTF_TARGET:g} while retraining"] = (
                    f"{verdict} ({rtf:.3f}, {epochs} epochs in the window)"
                )
            else:
                out[f"{phase}: RTF >= {RTF_TARGET:g} while retraining"] = (
                    f"not measured: no epoch completed in the window (RTF {rtf:.3f} with the "
                    "training process started, not shown to be training)"
                )
    return out


@contextmanager
def _console(prefix: str, loop: str = "process") -> Iterator[tuple[Any, Path]]:
    """A started console with the simulated robot on free ports and a scratch store."""
    from smi_console.server.bootstrap import ServeOptions, build_console
    from smi_console.server.config import ServerConfig

    tmp = Path(tempfile.mkdtemp(prefix=prefix))
    cfg = ServerConfig(
        port=0, viser_port=0, data_dir=tmp / "data", models_dir=tmp / "models", loop=loop
    )
    console = build_console(ServeOptions(config=cfg))
    console.start()
    try:
        yield console, tmp
    finally:
        console.stop()
        shutil.rmtree(tmp, ignore_errors=True)


def _soak(args: argparse.Namespace) -> dict:
    from smi_console.bench.soak import soak

    if args.minutes <= 0 or args.clients < 0 or args.inject_every <= 0:
        raise ConfigError("--minutes and --inject-every must be > 0 and --clients >= 0")
    if args.gil_switch_ms is not None and not 0 < args.gil_switch_ms <= 100:
        raise ConfigError(f"--gil-switch-ms must lie in (0, 100], got {args.gil_switch_ms}")
    before = sys.getswitchinterval()
    if args.gil_switch_ms is not None:  # process-wide: the console runs in this process
        sys.setswitchinterval(args.gil_switch_ms / 1000.0)
    try:
        with _console("smi-bench-soak-", args.loop) as (console, tmp):
            result = soak(
                console,
                minutes=0.1 if args.quick else float(args.minutes),
                clients=int(args.clients),
                inject_every_s=float(args.inject_every),
                retrain=not args.no_retrain,
                baseline_s=3.0 if args.quick else float(args.seconds),
                start_retrain=_start_retrain,
                tmp=tmp,
            )
            result["interpreter switch interval (ms)"] = 1000.0 * sys.getswitchinterval()
            return result
    finally:
        sys.setswitchinterval(before)


def run(args: argparse.Namespace) -> dict:
    if args.minutes is not None:
        return _soak(args)
    seconds = 3.0 if args.quick else float(args.seconds)
    kind = args.client_kind
    if kind == "auto":
        kind = "browser" if Path(CHROMIUM).exists() else "ws"
    result: dict[str, Any] = {
        "clients": kind,
        "seconds per phase": seconds,
        "held injection": f"{HELD_MOTION} on both patches",
    }
    with _console("smi-bench-console-", args.loop) as (console, tmp):
        _hold_injection(console)
        time.sleep(1.0)
        inner = getattr(console.state.loop, "loop", None)  # on a thread: the control loop
        result["loop thread niceness"] = getattr(inner, "priority", None)
        result["loop runs in"] = args.loop
        result["no clients"] = _measure(console, seconds)
        for n in (1, 3):
            clients = (_BrowserClients if kind == "browser" else _WsClients)(console, n)
            try:
                time.sleep(2.0)
                result[f"{n} client{'s' if n > 1 else ''}"] = _measure(console, seconds)
            finally:
                clients.close()
        if not args.no_retrain:
            _start_retrain(console, tmp)
            time.sleep(8.0)  # the training process imports torch and starts
            clients = (_BrowserClients if kind == "browser" else _WsClients)(console, 1)
            try:
                time.sleep(2.0)
                e0 = console.state.jobs.status()["epoch"]
                r = _measure(console, seconds)
                st = console.state.jobs.status()
                r["retrain state"] = st["state"]
                r["retrain epochs in the window"] = st["epoch"] - e0
                name = (
                    "1 client + retrain"
                    if r["retrain epochs in the window"] > 0
                    else ("1 client, retrain started (no epoch in the window)")
                )
                result[name] = r
            finally:
                clients.close()
    result["targets"] = (
        f"heatmaps <= {HEAT_TARGET_PCT:g} % of a core at 30 Hz; "
        f"RTF >= {RTF_TARGET:g} while a retrain runs"
    )
    result["verdicts"] = _verdicts(result)
    return result
