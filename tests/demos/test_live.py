"""The demo driver in the console's live loop: run, take over, resume, success, stop.

The loop is ticked here, not in real time (the same ticks as the console's thread makes,
with the driver after each), so the test does not wait on the wall clock.
"""

from __future__ import annotations

import numpy as np
import pytest

from smi_console.demos.tasks.box import GOAL_TOL_M
from smi_console.errors import StateConflictError
from smi_console.paths import default_model_dir
from smi_console.server import live
from smi_console.server.adapter import TeleopLoopAdapter, build_live_loop


def _tick(adapter: TeleopLoopAdapter, n: int, stop_at: tuple[str, ...] = ()) -> str:
    for _ in range(n):
        adapter.loop.tick()
        status = adapter.demo.after_tick(adapter.loop.snapshot())
        if status.state in stop_at:
            break
    return adapter.demo.status.state


@pytest.fixture(scope="module")
def box() -> TeleopLoopAdapter:
    adapter = build_live_loop(default_model_dir(), task="box")
    yield adapter
    adapter.loop.source.close()


def test_a_task_scene_has_a_driver_and_a_plain_one_has_none(box: TeleopLoopAdapter) -> None:
    assert box.task == "box" and box.demo is not None
    st = box.snapshot().task
    assert st is not None and st.state == "loaded" and st.steps == 6 and st.title == "move box"
    plain = build_live_loop(None)
    try:
        assert plain.demo is None and plain.snapshot().task is None
        plain.submit(live.RunDemo())  # no task: said, nothing happens
        assert "no task is loaded" in plain.loop.last_error
    finally:
        plain.loop.source.close()


def test_run_take_over_resume_and_success(box: TeleopLoopAdapter) -> None:
    box.submit(live.RunDemo(seed=0))
    assert _tick(box, 5) == "starting"  # reset, objects placed, settling
    st = box.demo.status
    assert st.seed == 0 and st.motions == 0
    assert _tick(box, 100, ("running",)) == "running"
    assert box.loop.teleop  # the demo switched teleoperation on
    for _ in range(1000):  # the operator performs motions on the simulated hands
        _tick(box, 1)
        if box.demo.status.motions >= 1 and box.loop.source.status().injecting:
            break
    assert box.loop.source.status().injecting
    # a person injects: the operator drops its motion and waits
    box.submit(live.Inject(sides=("right",), motion="no-touch", duration_s=0.3))
    assert _tick(box, 2) == "taken-over"
    n = box.demo.status.motions
    _tick(box, 200)
    assert box.demo.status.state == "taken-over" and box.demo.status.motions == n
    box.submit(live.RunDemo(seed=0, resume=True))
    assert _tick(box, 2) == "running"
    state = _tick(box, 9000, ("success", "failed"))  # 90 s of simulated time at most
    st = box.demo.status
    assert state == "success", st
    assert st.step_index == st.steps - 1 and 5.0 < st.elapsed_s < 90.0
    data = box.loop.scene.data  # the box is on its goal (the task's own test said so)
    assert np.linalg.norm(data.body("box").xpos[:2] - data.site("box_goal").xpos[:2]) <= GOAL_TOL_M
    # success stays until the next run; the operator no longer acts
    n = st.motions
    assert _tick(box, 100) == "success" and box.demo.status.motions == n


class _LosesHold:
    """On the box scene: step 2 lowers the left hand and needs a precondition that fails
    from 0.5 s after the step starts, for 1.5 s (longer than the operator's 1 s)."""

    name = title = "loses hold"
    scene = "box"
    time_limit_s = 5.0
    bodies = ("box",)
    sites = ()
    joints = ()

    def __init__(self) -> None:
        self.t0: float | None = None

    def steps(self) -> tuple:
        from smi_console.demos.goals import Goal
        from smi_console.demos.task import Step

        def down(v):  # noqa: ANN001, ANN202
            self.t0 = v.t if self.t0 is None else self.t0
            return Goal("move", ee=(("left", v.ee["left"] + np.array([0.0, 0.0, -0.12])),))

        return (
            Step("ready", lambda v: Goal("nothing")),
            Step("down", down, holds=self._holds, redo_from="ready"),
        )

    def _holds(self, v) -> bool:  # noqa: ANN001
        return self.t0 is None or not self.t0 + 0.5 <= v.t < self.t0 + 2.0

    def success(self, view) -> bool:  # noqa: ANN001
        return False

    def failure(self, view) -> str | None:  # noqa: ANN001
        return None


def test_the_live_status_counts_the_operator_taking_hold_again(
    box: TeleopLoopAdapter, monkeypatch: pytest.MonkeyPatch
) -> None:
    from smi_console.demos import live as live_demo

    monkeypatch.setattr(live_demo, "get_task", lambda name: _LosesHold())
    box.submit(live.RunDemo(seed=0))
    assert _tick(box, 2) == "starting" and box.demo.status.redos == 0
    state = _tick(box, 1500, ("failed", "success"))  # the task's 5 s limit ends it
    st = box.demo.status
    assert state == "failed" and "within 5 s" in st.message
    assert st.redos == 1 and st.step == "down"
    assert box.snapshot().task.redos == 1  # the tick the browser gets carries it


def test_stop_and_a_run_without_a_classifier(box: TeleopLoopAdapter) -> None:
    box.submit(live.RunDemo(seed=1))
    assert _tick(box, 100, ("running",)) == "running"
    box.submit(live.StopDemo())
    assert _tick(box, 1) == "loaded" and "stopped" in box.demo.status.message
    box.loop.submit(live.SwapModel(classifier=None, name=None))
    box.submit(live.RunDemo(seed=1))
    assert _tick(box, 2) == "loaded"
    assert "activate a model" in box.demo.status.message


def test_load_task_rebuilds_the_scene_and_keeps_the_classifier() -> None:
    adapter = build_live_loop(default_model_dir())
    models = []
    adapter.on_model = models.append
    try:
        name = adapter.snapshot().model
        n0 = adapter.loop.scene.model.nbody
        adapter.submit(live.LoadTask("coffee"))
        assert adapter.task == "coffee" and adapter.snapshot().task.task == "coffee"
        assert models and models[-1].nbody > n0 and adapter.snapshot().model == name
        adapter.submit(live.LoadTask("none"))
        assert adapter.snapshot().task is None and models[-1].nbody == n0
        with pytest.raises(Exception, match="task"):
            adapter.load_task("kitchen")  # type: ignore[arg-type]
    finally:
        adapter.loop.source.close()


def test_a_driver_refuses_a_scene_without_the_task_s_objects() -> None:
    from smi_console.demos.live import LiveDemo

    adapter = build_live_loop(None)
    try:
        with pytest.raises(StateConflictError, match="load the coffee task"):
            LiveDemo(adapter.loop, "coffee")
    finally:
        adapter.loop.source.close()
