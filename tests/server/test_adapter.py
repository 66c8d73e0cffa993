"""The console's adapter around the real control loop: failing ticks are reported, latch
the e-stop, and a run of them resets the scene instead of freezing the console."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import pytest

from smi_console.server import ConsoleState, ServerConfig, adapter


@pytest.fixture
def sim_state(tmp_path: Path):
    loop = adapter.build_live_loop(None)
    loop.start()
    yield ConsoleState(ServerConfig(port=0, viser=False), loop)
    loop.stop()


def _until(cond: Callable[[], object], timeout: float = 10.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < timeout
        time.sleep(0.02)


def _fault(loop: adapter.TeleopLoopAdapter, n: float) -> dict[str, float]:
    """Make the real source's read fail for the next ``n`` ticks (``inf``: for good)."""
    source = loop.loop.source
    read = source.read
    left = {"n": n}

    def flaky(t: float):
        if left["n"] > 0:
            left["n"] -= 1
            raise RuntimeError("sensor bus fault")
        return read(t)

    source.read = flaky  # a fault injected into the real source
    return left


def test_a_failing_tick_is_reported_latches_the_estop_and_the_loop_goes_on(sim_state) -> None:
    loop = sim_state.loop
    fail = _fault(loop, 3)
    t0 = time.monotonic()
    while fail["n"] > 0 or loop.snapshot().seq < 10:
        assert time.monotonic() - t0 < 5
        time.sleep(0.02)
    time.sleep(0.1)
    view = loop.snapshot()
    assert "sensor bus fault" in loop.error and view.safety.estop is True
    seq = view.seq
    time.sleep(0.2)
    assert loop.snapshot().seq > seq  # still ticking
    assert any("sensor bus fault" in b for b in sim_state.extra_status()["banners"])


def test_a_run_of_failed_ticks_resets_the_scene_and_says_so(sim_state, monkeypatch) -> None:
    monkeypatch.setattr(adapter, "MAX_FAILED_TICKS", 20)
    loop = sim_state.loop
    _until(lambda: loop.snapshot().seq > 50)
    before = loop.snapshot().seq
    left = _fault(loop, 30)  # more than 20 in a row: one reset, then the fault clears
    _until(lambda: left["n"] == 0 and loop.snapshot().seq > 20)
    time.sleep(0.1)
    view = loop.snapshot()
    assert loop.resets == 1
    assert view.seq < before + 60  # the reset restarted the tick count
    assert "scene was reset after 20 failed ticks" in loop.error
    assert view.safety.estop is True  # still latched: the operator releases it
    banners = sim_state.extra_status()["banners"]
    assert any("scene was reset" in b for b in banners), banners
    seq = view.seq
    time.sleep(0.2)
    assert loop.snapshot().seq > seq  # ticking again


def test_a_fault_that_resets_do_not_clear_stops_the_loop_with_a_clear_message(
    sim_state, monkeypatch
) -> None:
    monkeypatch.setattr(adapter, "MAX_FAILED_TICKS", 10)
    monkeypatch.setattr(adapter, "MAX_RESETS", 2)
    loop = sim_state.loop
    _fault(loop, float("inf"))
    _until(lambda: "stopped" in (loop.error or ""))
    assert loop.resets == 2
    assert "restart smi-console serve" in loop.error
    assert not loop._worker.running
