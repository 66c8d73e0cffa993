"""The live loop on the UDP source, fed by the emulated driver over loopback."""

import threading

import numpy as np

from smi_console.control.loop import TeleopLoop
from smi_console.sources.network import UdpSource
from smi_console.sources.sender import SendConfig, send
from tests.control.test_loop import FixedClassifier, pressed_frames


def _run(loop: TeleopLoop, stop: threading.Event, snaps: list) -> threading.Thread:
    def tick():
        snaps.append(loop.tick())

    th = threading.Thread(target=loop.run_realtime, args=(stop, tick), daemon=True)
    th.start()
    return th


def test_a_sender_that_dies_stops_the_robot_within_the_watchdog_and_it_resumes(
    robot_scene_factory,
) -> None:
    source = UdpSource("127.0.0.1", 0)
    loop = TeleopLoop(robot_scene_factory(), source, FixedClassifier("push", "push"))
    stop, snaps = threading.Event(), []
    th = _run(loop, stop, snaps)
    to = ("127.0.0.1", source.port)
    try:
        send(iter(pressed_frames(150)), to)  # 1.5 s, then the driver is gone
        threading.Event().wait(0.5)
        n_first = len(snaps)
        send(iter(pressed_frames(100)), to)  # a new driver (its sequence from 0)
        threading.Event().wait(0.3)
    finally:
        stop.set()
        th.join(5)
        loop.close()
    first = snaps[:n_first]
    fed = [s for s in first if s.frame_ok]
    assert len(fed) >= 140
    assert np.abs(fed[-1].commands).max() > 0  # both pushes drove the robot
    t_last = fed[-1].t
    tripped = next(s for s in first if s.t > t_last and s.safety.watchdog)
    # the watchdog's timeout (0.1 s), checked every tick (10 ms)
    assert tripped.t - t_last <= 0.1 + 0.01 + 1e-6
    assert np.all(tripped.commands == 0)
    assert all(np.all(s.commands == 0) for s in first if s.t >= tripped.t)
    resumed = snaps[n_first:]
    assert any(s.frame_ok and not s.safety.watchdog for s in resumed)  # it resumed cleanly
    assert any(np.abs(s.commands).max() > 0 for s in resumed)  # and drove again
    st = source.stats()
    assert st.restarts == 2 and st.lost == 0 and st.malformed == 0
    assert snaps[-1].source.kind == "udp" and snaps[-1].source.stream.received == 500


def test_a_source_frame_s_validity_reaches_the_snapshot(robot_scene_factory) -> None:
    source = UdpSource("127.0.0.1", 0)
    loop = TeleopLoop(robot_scene_factory(), source, None)
    try:
        send(iter(pressed_frames(5)), ("127.0.0.1", source.port), SendConfig(rate_hz=1000))
        threading.Event().wait(0.1)
        snap = loop.tick()
        assert snap.frame_ok and snap.frame_valid == (True, True) and snap.frame_seq == 0
        assert snap.frame_stamp is not None
    finally:
        loop.close()
