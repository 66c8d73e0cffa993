"""Recording from the real control loop: a scene reset during a recording ends it cleanly."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from smi_console.server import ConsoleState, ServerConfig, live
from smi_console.server.dataset import Dataset
from smi_console.server.recorder import start_recording


@pytest.fixture
def sim_state(tmp_path: Path):
    from smi_console.server.adapter import build_sim_loop

    loop = build_sim_loop(None)
    loop.start()
    ds = Dataset(tmp_path / "data")
    yield ConsoleState(ServerConfig(port=0, viser=False), loop, dataset=ds)
    loop.stop()
    ds.close()


def _finished(state: ConsoleState, timeout: float = 20.0) -> dict:
    t0 = time.monotonic()
    while not (state.recording or {}).get("finished"):
        assert time.monotonic() - t0 < timeout, state.recording
        time.sleep(0.05)
    return state.recording


def test_a_reset_during_a_recording_ends_it_with_a_clear_message(sim_state) -> None:
    start_recording(sim_state, label="push", sides=("right",))
    time.sleep(0.5)
    t0 = time.monotonic()
    sim_state.loop.submit(live.ResetScene())
    rec = _finished(sim_state)
    assert time.monotonic() - t0 < 3.0  # not the recorder's timeout
    assert "reset" in rec["error"] and "record again" in rec["error"]
    assert sim_state.dataset.list() == []
    start_recording(sim_state, label="push", sides=("right",))  # the next one works
    rec = _finished(sim_state)
    assert "error" not in rec, rec
    assert [r["label"] for r in sim_state.dataset.list()] == ["push"]


def test_a_failing_tick_is_reported_latches_the_estop_and_the_loop_goes_on(sim_state) -> None:
    loop = sim_state.loop
    source = loop.loop.source
    read = source.read
    fail = {"n": 3}

    def flaky(t: float):
        if fail["n"] > 0:
            fail["n"] -= 1
            raise RuntimeError("sensor bus fault")
        return read(t)

    source.read = flaky  # a fault injected into the real source
    t0 = time.monotonic()
    while fail["n"] > 0 or loop.view().seq < 10:
        assert time.monotonic() - t0 < 5
        time.sleep(0.02)
    time.sleep(0.1)
    view = loop.view()
    assert "sensor bus fault" in view.safety["loop_error"] and view.safety["estop"] is True
    seq = view.seq
    time.sleep(0.2)
    assert loop.view().seq > seq  # still ticking
    assert any("sensor bus fault" in b for b in sim_state.extra_status()["banners"])
