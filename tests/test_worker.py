"""The one thread lifecycle: start once, stop and join, start again, stop from inside."""

from __future__ import annotations

import threading
import time

from smi_console.worker import Worker


def test_a_worker_runs_until_stopped_and_can_start_again() -> None:
    ticks: list[str] = []

    def run(stop: threading.Event) -> None:
        ticks.append(threading.current_thread().name)
        while not stop.wait(0.005):
            pass

    w = Worker("smi-test", run)
    w.start()
    w.start()  # already running: not a second thread
    time.sleep(0.05)
    assert w.running and ticks == ["smi-test"]
    w.stop()
    assert not w.running
    w.start()
    time.sleep(0.05)
    w.stop()
    assert ticks == ["smi-test", "smi-test"] and not w.running


def test_a_worker_may_stop_itself() -> None:
    done = threading.Event()
    w: Worker

    def run(stop: threading.Event) -> None:
        w.stop()  # no join on itself (that would raise)
        done.set()

    w = Worker("smi-self-stop", run)
    w.start()
    assert done.wait(2.0)
    assert w.stop_event.is_set()
