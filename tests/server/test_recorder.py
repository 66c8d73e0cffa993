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
    from smi_console.server.adapter import build_live_loop

    loop = build_live_loop(None)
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
