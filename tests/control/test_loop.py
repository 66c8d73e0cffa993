import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS, class_index
from smi_console.control.commands import BaseLock, EStop, Inject, Release, Teleop
from smi_console.control.force import force_magnitude
from smi_console.control.loop import TeleopLoop
from smi_console.control.mapping import COMMAND_NAMES
from smi_console.sources.replay import ReplaySource

VX, WHEEL = COMMAND_NAMES.index("vx"), COMMAND_NAMES.index("wheel")


class FixedClassifier:
    """A classifier whose output the test sets (the chain after it is what is tested)."""

    classes = CLASS_SLUGS

    def __init__(self, left: str = "no-touch", right: str = "no-touch") -> None:
        self.set(left, right)

    def set(self, left: str, right: str) -> None:
        self.out = np.zeros((2, len(CLASS_SLUGS)))
        self.out[0, class_index(left)] = 1.0
        self.out[1, class_index(right)] = 1.0

    def reset(self, side=None) -> None:
        pass

    def step(self, frames):
        return self.out.copy()


def pressed_frames(n: int, newtons: float = 10.0) -> np.ndarray:
    """``n`` ticks of both patches pressed with ``newtons`` spread over all pads."""
    f = np.zeros(301, np.float32)
    f[(np.arange(43)[:, None] * 7 + np.arange(3)).ravel()] = 0.01
    f *= newtons / force_magnitude(f, "right")
    return np.tile(f, (n, 2, 1))


def make_loop(robot_scene_factory, frames, classifier):
    return TeleopLoop(robot_scene_factory(), ReplaySource(frames), classifier)


def yaw(quat) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def test_no_touch_leaves_the_robot_still(robot_scene_factory):
    loop = make_loop(robot_scene_factory, np.zeros((200, 2, 301), np.float32), None)
    s0 = loop.snapshot()
    s1 = loop.run(2.0)
    assert np.all(s1.commands == 0)
    for side in ("left", "right"):
        assert np.linalg.norm(s1.ee[side][0] - s0.ee[side][0]) < 0.002
    assert np.linalg.norm(s1.base[0] - s0.base[0]) < 0.002
    np.testing.assert_allclose(s1.gripper, s0.gripper, atol=1e-6)


def test_frames_that_stop_zero_every_command_within_100_ms_and_one_tick(robot_scene_factory):
    loop = make_loop(
        robot_scene_factory, pressed_frames(100), FixedClassifier("push", "torque-right")
    )
    s = loop.run(1.0)
    assert s.commands[1, VX] > 0 and s.commands[0, WHEEL] > 0
    t_last = s.t
    while np.any(loop.snapshot().commands != 0):
        loop.tick()
        assert loop.snapshot().t - t_last <= 0.1 + 0.01 + 1e-9  # checked every tick
    assert loop.snapshot().safety.watchdog
    loop.run(0.5)
    assert loop.snapshot().safety.counts == {"watchdog": 1}


def test_a_malformed_frame_zeroes_every_command_at_the_next_control_tick(robot_scene_factory):
    frames = pressed_frames(200)
    frames[100, 1, 17] = np.nan
    loop = make_loop(robot_scene_factory, frames, FixedClassifier("torque-right", "torque-right"))
    s = loop.run(1.0)
    assert np.all(s.commands[:, VX] > 0)
    loop.tick()  # the malformed frame
    while loop.seq % 5:
        loop.tick()
    s = loop.snapshot()
    assert np.all(s.commands == 0) and s.safety.malformed
    assert s.safety.counts == {"malformed": 1}
    assert loop.run(0.5).commands[1, VX] > 0  # recovers after good frames


def test_estop_latches_until_released_and_teleop_off_sends_nothing(robot_scene_factory):
    loop = make_loop(robot_scene_factory, pressed_frames(500), FixedClassifier("pull", "pull"))
    assert loop.run(0.5).commands[0, WHEEL] < 0
    loop.submit(EStop())
    for _ in range(3):
        s = loop.run(0.3)
        assert np.all(s.commands == 0) and s.safety.estop
    loop.submit(Release())
    assert loop.run(0.5).commands[0, WHEEL] < 0
    loop.submit(Teleop(False))
    s = loop.run(0.2)
    assert np.all(s.commands == 0) and np.any(s.commands_raw != 0)
    assert s.safety.counts == {"estop": 1, "release": 1}


def test_a_locked_base_holds_the_wheels_still_while_the_arms_follow(robot_scene_factory):
    clf = FixedClassifier("push", "push")
    loop = make_loop(robot_scene_factory, pressed_frames(600), clf)
    assert loop.run(0.5).commands[0, WHEEL] > 0
    loop.submit(BaseLock(True))
    loop.tick()
    while loop.seq % 5:  # the next command tick stops the wheels at once
        loop.tick()
    s = loop.snapshot()
    assert s.base_locked and np.all(s.commands[:, WHEEL] == 0)
    assert np.all(s.commands_raw[:, WHEEL] > 0)  # computed, not applied
    x0 = loop.run(0.5).base[0].copy()  # it was driving: it comes to rest
    clf.set("push", "torque-right")
    s = loop.run(1.0)
    assert s.commands[1, VX] > 0 and np.all(s.commands[:, WHEEL] == 0)  # the arm follows
    assert np.linalg.norm(s.base[0] - x0) < 0.002  # the base stayed put
    clf.set("push", "push")
    loop.submit(BaseLock(False))
    loop.tick()
    while loop.seq % 5:
        loop.tick()
    first = loop.snapshot().commands[0, WHEEL]
    safety = loop.config.safety
    assert 0 < first <= safety.max_accel[WHEEL] / safety.rate_hz + 1e-9  # starts from zero
    assert not loop.run(0.5).base_locked


def test_push_on_both_patches_drives_forward_and_opposite_pushes_turn(robot_scene_factory):
    clf = FixedClassifier("push", "push")
    loop = make_loop(robot_scene_factory, pressed_frames(400), clf)
    s0 = loop.snapshot()
    s1 = loop.run(2.0)
    heading = yaw(s0.base[1])
    moved = s1.base[0] - s0.base[0]
    forward = moved @ np.array([np.cos(heading), np.sin(heading), 0.0])
    assert forward > 0.05 and abs(yaw(s1.base[1]) - heading) < 0.05
    clf.set("push", "pull")  # left wheel forward, right wheel back: turn right (clockwise)
    s2 = loop.run(2.0)
    assert yaw(s2.base[1]) - yaw(s1.base[1]) < -0.2
    assert np.linalg.norm(s2.base[0][:2] - s1.base[0][:2]) < 0.5 * forward


def test_the_pseudo_force_scales_the_command(robot_scene_factory):
    speeds = []
    for newtons in (4.0, 8.0):
        loop = make_loop(
            robot_scene_factory, pressed_frames(100, newtons), FixedClassifier(right="torque-left")
        )
        speeds.append(-loop.run(0.6).commands[1, VX])
    cfg = loop.config.mapping
    k, dz = cfg.gains[VX], cfg.deadzones[VX]
    np.testing.assert_allclose(speeds, [k * 4 - dz, k * 8 - dz], rtol=1e-3)


def test_snapshots_are_read_only_and_bad_intents_do_not_stop_the_loop(robot_scene_factory):
    loop = make_loop(robot_scene_factory, pressed_frames(50), None)
    loop.submit(Inject(("right",), "push"))  # a replay cannot inject
    s = loop.run(0.1)
    assert "cannot perform Inject" in s.last_error
    with pytest.raises(ValueError):
        s.commands[0, 0] = 1.0
    assert loop.history(5).shape == (5, 2, 301)


def test_the_real_time_thread_ticks_takes_intents_and_stops(robot_scene_factory):
    import threading
    import time

    loop = make_loop(robot_scene_factory, pressed_frames(500), FixedClassifier("push", "push"))
    loop.start()
    loop.submit(EStop())
    time.sleep(0.4)
    loop.stop()
    s = loop.snapshot()
    assert s.seq >= 10 and s.safety.estop and np.all(s.commands == 0)
    assert not any(t.name == "smi-teleop" for t in threading.enumerate())


def test_real_time_pacing_catches_up_late_ticks_and_drops_only_a_stall():
    import time

    from smi_console.control.timing import Pacer

    pacer, waits = Pacer(0.01, max_lag_s=0.1), []
    pacer.due = time.perf_counter() + 0.04  # ahead of time: waits for the rest
    pacer.wait(waits.append)
    assert len(waits) == 1 and 0.0 < waits[0] <= 0.05  # (less if this thread was preempted)
    due = pacer.due = time.perf_counter() - 0.04  # 30 ms late after this tick: no wait,
    pacer.wait(waits.append)  # the schedule stays (the next ticks catch up)
    assert len(waits) == 1 and pacer.due == due + 0.01 and pacer.lost_s == 0.0
    pacer.due = time.perf_counter() - 0.5  # a stall beyond max_lag_s: dropped and counted
    pacer.wait(waits.append)
    assert len(waits) == 1 and 0.45 < pacer.lost_s < 1.0
    assert pacer.due >= time.perf_counter() - 0.05  # the schedule restarts now


def test_the_real_time_thread_asks_for_its_priority(robot_scene_factory):
    import os
    import time

    from smi_console.control.loop import LoopConfig
    from smi_console.errors import ConfigError

    own = os.getpriority(os.PRIO_PROCESS, 0)
    cfg = LoopConfig(priority=min(19, own + 3))  # raising niceness needs no privilege
    loop = TeleopLoop(robot_scene_factory(), ReplaySource(pressed_frames(50)), None, cfg)
    loop.start()
    time.sleep(0.2)
    loop.stop()
    assert loop.priority == min(19, own + 3)
    assert os.getpriority(os.PRIO_PROCESS, 0) == own  # the rest of the process keeps its own
    with pytest.raises(ConfigError, match="niceness"):
        LoopConfig(priority=-30)


def test_an_estop_zeroes_every_command_at_the_very_next_tick(robot_scene_factory):
    """Not at the next 20 Hz command tick: the tick that takes the intent stops."""
    loop = make_loop(robot_scene_factory, pressed_frames(500), FixedClassifier("pull", "pull"))
    for offset in range(5):  # whatever the phase of the command ticks
        loop.run(0.5 + 0.01 * offset)
        assert np.any(loop.snapshot().commands != 0)
        loop.submit(EStop())
        assert np.all(loop.tick().commands == 0)
        loop.submit(Release())


def test_a_silent_patch_stops_its_own_side_within_the_watchdog_and_one_tick(
    robot_scene_factory,
):
    frames = pressed_frames(400)
    valid = np.ones((400, 2), bool)
    valid[150:, 0] = False  # the left patch goes silent at tick 150
    src = ReplaySource(frames, valid=valid)
    loop = TeleopLoop(robot_scene_factory(), src, FixedClassifier("pull", "pull"))
    loop.run(1.5)
    s = loop.snapshot()
    assert np.any(s.commands[0] != 0) and np.any(s.commands[1] != 0)
    t_last = s.t
    while np.any(loop.snapshot().commands[0] != 0):
        loop.tick()
        assert loop.snapshot().t - t_last <= 0.1 + 0.01 + 1e-9
    s = loop.snapshot()
    assert s.safety.side_stale == (True, False) and not s.safety.watchdog
    assert np.any(loop.run(0.3).commands[1] != 0)  # the right side goes on
