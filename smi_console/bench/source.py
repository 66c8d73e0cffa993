"""``smi-console bench source``: the live loop on the UDP source, clean stream vs faults.

The emulated driver (``smi-console skin-send``, a process of its own, as hardware would
be) streams frames of the simulated hands over loopback: recorded here first (10 s of
the hands performing every motion in turn), then played in a loop, because a patch driver
does no physics (on 2 cores a driver that steps the hands' physics live falls below
100 Hz beside the loop); the live loop (the shipped model,
mapping, safety, IK, physics of the robot) runs on its real-time thread in this process.
Two runs of ``--seconds`` each, the baseline first: a clean stream, then ``--loss`` and
``--jitter``. Each run ends with a SIGKILL of the driver; the time until every command is
0 (the watchdog) is measured on the wall clock.

Reported per run, over the measured window (after a second of settling): the loop's
real-time factor and the lag it dropped, the stream's counters (received, lost, late,
reordered, dropped, duplicated, malformed, restarts) and the share of frames lost, the playout
latency (median and p95, sensor stamp → playout), the watchdog trips while streaming, and
the stop time after the kill (wall clock; it includes the frames still buffered) and
after the last frame the loop played (loop time: the watchdog's own delay).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np

RTF_TARGET = 0.95
_COUNTS = (
    "received",
    "lost",
    "late",
    "reordered",
    "dropped",
    "duplicated",
    "malformed",
    "restarts",
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seconds", type=float, default=20.0, help="streaming time per run")
    p.add_argument("--loss", type=float, default=0.05, help="datagram loss of the faulty run")
    p.add_argument("--jitter", type=float, default=20.0, help="jitter (ms) of the faulty run")
    p.add_argument("--model", default=None, help="classifier (default: the shipped model)")


def _record(path: str, seconds: float = 10.0) -> str:
    """``seconds`` of the simulated hands' frames in ``path`` (``.npy``)."""
    from itertools import islice

    from smi_console.sources.sender import sim_frames

    frames = np.stack(list(islice(sim_frames(every_s=2.0, duration_s=1.5), int(seconds * 100))))
    np.save(path, frames)
    return path


def _sender(frames: str, port: int, seconds: float, loss: float, jitter: float) -> subprocess.Popen:
    cmd = [
        sys.executable, "-m", "smi_console.cli", "skin-send", "--from", f"replay:{frames}",
        "--to", f"udp://127.0.0.1:{port}", "--seconds", str(seconds + 30),
        "--loss", str(loss), "--jitter", str(jitter),
    ]  # fmt: skip
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _one(model_dir, frames: str, seconds: float, loss: float, jitter: float) -> dict[str, Any]:
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.control.loop import TeleopLoop
    from smi_console.errors import SourceError
    from smi_console.sources.network import UdpSource
    from smi_console.sources.sim import build_robot_scene

    source = UdpSource("127.0.0.1", 0)
    clf = StreamingClassifier.load(model_dir) if model_dir is not None else None
    loop = TeleopLoop(build_robot_scene(), source, clf, model_name="bench")
    proc = _sender(frames, source.port, seconds, loss, jitter)
    try:
        t0 = time.monotonic()
        while source.stats().received < 50:  # the driver is up
            if time.monotonic() - t0 > 60 or proc.poll() is not None:
                proc.kill()
                why = proc.communicate()[1].decode(errors="replace").strip()[-300:]
                raise SourceError(f"skin-send did not start streaming: {why or 'no output'}")
            time.sleep(0.05)
        loop.start()
        time.sleep(1.0)  # settle
        s0, w0, lost0 = loop.snapshot(), time.perf_counter(), loop.lost_s
        st0 = source.stats()
        trips0 = s0.safety.counts.get("watchdog", 0)
        time.sleep(seconds)
        s1, w1 = loop.snapshot(), time.perf_counter()
        st = source.stats()
        moved = bool(np.abs(s1.commands).max() > 0) or s1.frame_ok
        proc.send_signal(signal.SIGKILL)
        killed = time.perf_counter()
        stop_ms, after_frame_ms, last_fed = None, None, s1.t
        while time.perf_counter() - killed < 5:
            s = loop.snapshot()
            if s.frame_ok:
                last_fed = s.t
            if s.safety.watchdog and not np.any(s.commands):
                stop_ms = (time.perf_counter() - killed) * 1e3
                after_frame_ms = (s.t - last_fed) * 1e3
                break
            time.sleep(0.001)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        loop.close()
    d = {k: getattr(st, k) - getattr(st0, k) for k in _COUNTS}  # over the window only
    played = d["received"] - d["late"] - d["duplicated"] - d["dropped"]
    return {
        "rtf": round((s1.t - s0.t) / (w1 - w0), 3),
        "lag_dropped_s": round(loop.lost_s - lost0, 3),
        **d,
        "lost_share": round(d["lost"] / max(1, d["lost"] + played), 4),
        "latency_ms_median": None if st.latency_ms is None else round(st.latency_ms, 2),
        "latency_ms_p95": None if st.latency_p95_ms is None else round(st.latency_p95_ms, 2),
        "watchdog_trips": s1.safety.counts.get("watchdog", 0) - trips0,
        "frames_reached_loop": moved,
        "stop_after_kill_ms": None if stop_ms is None else round(stop_ms, 1),
        "stop_after_last_frame_ms": None if after_frame_ms is None else round(after_frame_ms, 1),
    }


def run(args: argparse.Namespace) -> dict[str, Any]:
    from smi_console.server.bootstrap import shipped_model_dir

    seconds = 3.0 if args.quick else args.seconds
    model = args.model or shipped_model_dir()
    with tempfile.TemporaryDirectory() as tmp:
        frames = _record(os.path.join(tmp, "frames.npy"), 3.0 if args.quick else 10.0)
        clean = _one(model, frames, seconds, 0.0, 0.0)
        faulty = _one(model, frames, seconds, args.loss, args.jitter)
    ok = faulty["rtf"] >= RTF_TARGET and (faulty["stop_after_last_frame_ms"] or 1e9) <= 110
    return {
        "cpu": os.uname().machine,
        "seconds_per_run": seconds,
        "baseline_clean_stream": clean,
        f"loss_{args.loss:g}_jitter_{args.jitter:g}ms": faulty,
        "target": f"RTF >= {RTF_TARGET} with the faults; every command 0 within the watchdog "
        "(100 ms) + one tick of the last frame played",
        "target_met": ok,
    }
