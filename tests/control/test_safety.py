import numpy as np
import pytest

from smi_console.control.safety import SafetyConfig, SafetyMonitor, stop_reasons

CFG = SafetyConfig()
DT = 1.0 / CFG.rate_hz
GOOD = np.full((2, 301), 0.2, dtype=np.float32)
MOVE = np.tile(np.array([0.05, -0.05, 0.02, 0.1, 0.0, -0.2, 0.01, 2.0]), (2, 1))
TOUCH = dict(no_touch_prob=np.zeros(2), force_n=np.full(2, 8.0))


def run_ticks(mon: SafetyMonitor, n: int, t0: float = 0.0, cmd=MOVE) -> tuple[np.ndarray, float]:
    """n control ticks, each preceded by five good 100 Hz frames."""
    t = t0
    out = None
    for _ in range(n):
        for _ in range(5):
            t += 0.01
            mon.frame(GOOD, t)
        out = mon.gate(cmd, t, **TOUCH)
    return out, t


def test_commands_pass_once_ramped_up_under_the_acceleration_limit():
    mon = SafetyMonitor(CFG)
    first, _ = run_ticks(mon, 1)
    dmax = np.asarray(CFG.max_accel) * DT
    np.testing.assert_allclose(np.abs(first), np.minimum(np.abs(MOVE), dmax))
    steady, _ = run_ticks(mon, 20)
    np.testing.assert_allclose(steady, MOVE)


def test_every_change_per_tick_stays_within_the_acceleration_limit():
    mon = SafetyMonitor(CFG)
    rng = np.random.default_rng(0)
    prev = np.zeros((2, 8))
    t = 0.0
    vmax = np.asarray(CFG.max_velocity)
    for _ in range(200):
        target = rng.uniform(-2, 2, size=(2, 8)) * vmax
        out, t = run_ticks(mon, 1, t, cmd=target)
        assert np.all(np.abs(out - prev) <= np.asarray(CFG.max_accel) * DT + 1e-12)
        assert np.all(np.abs(out) <= vmax + 1e-12)
        prev = out


def test_watchdog_zeroes_everything_within_one_tick_when_frames_stop():
    mon = SafetyMonitor(CFG)
    _, t = run_ticks(mon, 20)
    # frames stop: the next control ticks at +50 ms (still fine) and +150 ms (overdue)
    assert np.any(mon.gate(MOVE, t + 0.05, **TOUCH) != 0)
    out = mon.gate(MOVE, t + 0.15, **TOUCH)
    assert np.all(out == 0)
    st = mon.state()
    assert st.watchdog and st.counts["watchdog"] == 1 and st.all_stopped
    assert "watchdog" in stop_reasons(st)
    # the event is counted once per outage, and motion resumes when frames return
    mon.gate(MOVE, t + 0.2, **TOUCH)
    assert mon.state().counts["watchdog"] == 1
    out, _ = run_ticks(mon, 20, t + 0.2)
    assert not mon.state().watchdog and np.allclose(out, MOVE)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((2, 300), dtype=np.float32),
        np.zeros((301,), dtype=np.float32),
        np.where(np.eye(2, 301) > 0, np.nan, 0.1),
        np.full((2, 301), 1.5),
        np.full((2, 301), -0.01),
        "not a frame",
    ],
    ids=["short", "one-patch", "nan", "above-1", "below-0", "string"],
)
def test_a_malformed_frame_zeroes_every_command_at_the_next_tick_and_is_counted(bad):
    mon = SafetyMonitor(CFG)
    _, t = run_ticks(mon, 20)
    assert mon.frame(bad, t + 0.01) is None
    out = mon.gate(MOVE, t + 0.01, **TOUCH)
    assert np.all(out == 0)
    st = mon.state()
    assert st.malformed and st.counts["malformed"] == 1
    assert st.last_event is not None and st.last_event.kind == "malformed"
    # recovers after recovery_frames good frames, then ramps
    out, _ = run_ticks(mon, 20, t + 0.01)
    assert not mon.state().malformed and np.allclose(out, MOVE)


def test_estop_latches_until_released():
    mon = SafetyMonitor(CFG)
    _, t = run_ticks(mon, 20)
    mon.estop(t)
    for _ in range(3):
        out, t = run_ticks(mon, 5, t)
        assert np.all(out == 0) and mon.state().estop
    mon.estop(t)  # pressing again does not count twice
    assert mon.state().counts["estop"] == 1
    mon.release(t)
    first, t = run_ticks(mon, 1, t)
    assert np.all(np.abs(first) <= np.asarray(CFG.max_accel) * DT + 1e-12)  # ramps again
    assert mon.state().counts == {"estop": 1, "release": 1}


def test_no_touch_and_low_force_stop_only_their_side():
    mon = SafetyMonitor(CFG)
    run_ticks(mon, 20)
    t = 2.0
    mon.frame(GOOD, t)
    out = mon.gate(MOVE, t, no_touch_prob=np.array([0.9, 0.1]), force_n=np.array([5.0, 5.0]))
    assert np.all(out[0] == 0) and np.any(out[1] != 0)
    out = mon.gate(MOVE, t + 0.01, no_touch_prob=np.zeros(2), force_n=np.array([5.0, 0.1]))
    assert np.all(out[1] == 0) and mon.state().side_stopped == (False, True)


def test_bad_safety_config_is_rejected():
    with pytest.raises(ValueError, match="max_velocity"):
        SafetyConfig(max_velocity=(1.0,) * 7)
