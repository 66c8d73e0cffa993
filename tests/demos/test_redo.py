"""A step's precondition (``Step.holds``): when it fails for the operator's
``lost_after_s``, the operator lets go and goes back to ``redo_from``; a shorter failure
(the fingers' flex under load) is ridden out. Run on the box scene with the oracle."""

from __future__ import annotations

import numpy as np
import pytest

from smi_console.demos.goals import Goal
from smi_console.demos.runner import DemoConfig, run_demo
from smi_console.demos.task import Step
from smi_console.demos.view import TaskView
from smi_console.errors import ConfigError


class _Reach:
    """Step 1 has nothing to do; step 2 lowers the left hand 12 cm (several seconds)
    and needs ``holds``, which fails from ``fail_at`` for ``fail_for`` seconds."""

    name = "reach"
    title = "reach"
    scene = "box"
    time_limit_s = 5.0
    bodies = ("box",)
    sites = ()
    joints = ()

    def __init__(self, fail_for: float, redo_from: str = "ready", fail_at: float = 1.5) -> None:
        self.fail_at, self.fail_for, self.redo_from = fail_at, fail_for, redo_from
        self.goals: list[float] = []  # the loop times at which step 2's goal was set

    def steps(self) -> tuple[Step, ...]:
        def down(v: TaskView) -> Goal:
            self.goals.append(v.t)
            return Goal("move", ee=(("left", v.ee["left"] + np.array([0.0, 0.0, -0.12])),))

        return (
            Step("ready", lambda v: Goal("nothing")),
            Step("down", down, holds=self._holds, redo_from=self.redo_from),
        )

    def _holds(self, v: TaskView) -> bool:
        return not self.fail_at <= v.t < self.fail_at + self.fail_for

    def success(self, view: TaskView) -> bool:
        return False

    def failure(self, view: TaskView) -> str | None:
        return None


def test_a_lasting_failure_makes_the_operator_let_go_and_start_the_step_over() -> None:
    task = _Reach(fail_for=1.5)
    r = run_demo(task, DemoConfig(seed=0))
    assert r.redos == 1
    lost = [m for m in r.motions if m.verdict == "lost"]
    assert len(lost) == 1 and lost[0].step == "down"
    # it let go after lost_after_s (1 s) of failure, and set a new goal after that
    assert lost[0].t1 == pytest.approx(task.fail_at + 1.0, abs=0.03)
    assert len(task.goals) == 2 and task.goals[1] >= lost[0].t1
    assert r.summary()["redos"] == 1


def test_a_brief_failure_is_ridden_out() -> None:
    task = _Reach(fail_for=0.5)
    r = run_demo(task, DemoConfig(seed=0))
    assert r.redos == 0 and len(task.goals) == 1
    assert all(m.verdict != "lost" for m in r.motions)


def test_a_precondition_needs_an_earlier_step_to_redo_from() -> None:
    with pytest.raises(ConfigError, match="together"):
        Step("x", lambda v: Goal("x"), holds=lambda v: True)
    with pytest.raises(ConfigError, match="not an earlier step"):
        run_demo(_Reach(fail_for=1.0, redo_from="down"), DemoConfig(seed=0))
