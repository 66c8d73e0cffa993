"""The live loop in a process of its own: built, started, commanded, stopped, orphan-proof."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
import pytest

from smi_console.errors import SourceError
from smi_console.server import live
from smi_console.server.loop_process import LoopSpec, ProcessLoop
from smi_console.server.procinfo import process_alive
from smi_console.sources.spec import SourceSpec


def _until(cond: Callable[[], object], timeout: float = 20.0) -> object:
    t0 = time.monotonic()
    while not (v := cond()):
        assert time.monotonic() - t0 < timeout, "timed out"
        time.sleep(0.02)
    return v


@pytest.fixture(scope="module")
def loop():
    lp = ProcessLoop(LoopSpec())
    lp.start()
    yield lp
    lp.stop()


def test_it_ticks_in_real_time_in_another_process(loop: ProcessLoop) -> None:
    assert loop.pid != os.getpid() and process_alive(loop.pid)
    assert loop.model.nbody > 10  # the child's MuJoCo model, for the 3D view
    s0 = loop.snapshot()
    t0 = time.monotonic()
    _until(lambda: loop.snapshot().seq > s0.seq + 150)
    s1, t1 = loop.snapshot(), time.monotonic()
    assert 0.5 < (s1.t - s0.t) / (t1 - t0) < 1.5  # real time, give or take the wait
    assert s1.xpos is not None and s1.source.kind == "sim"
    frames, valid = loop.history_with_validity(50)
    assert frames.shape == (50, 2, 301) and valid.all()


def test_intents_reach_the_child_s_loop(loop: ProcessLoop) -> None:
    loop.submit(live.Inject(sides=("left",), motion="push", duration_s=5.0))
    touch = _until(lambda: (loop.snapshot().source.injecting or {}).get("left"))
    assert touch.motion == "push"
    _until(lambda: loop.snapshot().frames[0].reshape(43, 7)[:, :3].max() > 0.05)  # pressed
    loop.submit(live.StopInject())
    _until(lambda: loop.snapshot().source.injecting is None)
    loop.submit(live.EStop(reason="test"))
    _until(lambda: loop.snapshot().safety.estop)
    loop.submit(live.Release())
    _until(lambda: not loop.snapshot().safety.estop)


def test_a_model_swap_travels_as_its_folder(loop: ProcessLoop) -> None:
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.server.bootstrap import shipped_model_dir

    folder = shipped_model_dir()
    clf = StreamingClassifier.load(folder)  # what the console loads to check the model
    loop.submit(live.SwapModel(model_dir=str(folder), classifier=clf, name="v0042"))
    _until(lambda: loop.snapshot().model == "v0042" and loop.snapshot().probs is not None)
    p = np.asarray(loop.snapshot().probs)
    assert p.shape == (2, 17) and np.allclose(p.sum(axis=1), 1.0, atol=1e-3)
    loop.submit(live.SwapModel())
    _until(lambda: loop.snapshot().model is None)


def test_ctrl_c_is_the_server_s_the_child_ticks_on(loop: ProcessLoop) -> None:
    """Ctrl-C in a terminal reaches the whole process group; the server decides."""
    os.kill(loop.pid, signal.SIGINT)
    seq = loop.snapshot().seq
    _until(lambda: loop.snapshot().seq > seq + 50)
    assert process_alive(loop.pid) and loop.error is None


def test_a_bad_source_is_raised_in_the_server() -> None:
    with pytest.raises(SourceError, match="no such store"):
        ProcessLoop(LoopSpec(source=SourceSpec("replay", "/nonexistent/x")))


def test_the_child_ends_when_its_server_is_killed(tmp_path) -> None:
    code = (
        "import time\n"
        "from smi_console.server.loop_process import LoopSpec, ProcessLoop\n"
        "lp = ProcessLoop(LoopSpec())\n"
        "lp.start()\n"
        "print(lp.pid, flush=True)\n"
        "time.sleep(600)\n"
    )
    server = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        child = int(server.stdout.readline())
        assert process_alive(child)
        server.send_signal(signal.SIGKILL)
        server.wait(10)
        _until(lambda: not process_alive(child), 10.0)
    finally:
        if server.poll() is None:
            server.kill()


def test_a_dead_child_is_said_and_stop_still_returns() -> None:
    lp = ProcessLoop(LoopSpec())
    lp.start()
    try:
        os.kill(lp.pid, signal.SIGKILL)
        _until(lambda: lp.error and "process ended" in lp.error)
        assert "restart smi-console serve" in lp.error
    finally:
        lp.stop()
