"""The simulated operator's choices, the goals' tests and the report's arithmetic."""

from __future__ import annotations

import numpy as np
import pytest

from smi_console.control.frames import twist_in_base
from smi_console.control.mapping import COMMAND_NAMES, MappingConfig
from smi_console.demos.goals import Goal, gripper_done, reached, tilt_error
from smi_console.demos.operator import Attempt, OperatorConfig, SimulatedOperator
from smi_console.demos.report import aggregate, wilson
from smi_console.demos.view import TaskView

EE = {"left": np.array([0.7, 0.16, 0.75]), "right": np.array([0.7, -0.16, 0.75])}


def _rot(axis, deg: float) -> np.ndarray:
    """The rotation by ``deg`` about ``axis`` (base frame)."""
    import mujoco

    q, m = np.empty(4), np.empty(9)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float) / np.linalg.norm(axis), np.radians(deg))
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


HOME = {"left": _rot([0, 1, 0], 23.0), "right": _rot([0, 1, 0], 23.0)}  # fingers 23 deg down


def view(
    t: float = 0.0, ee=None, gripper=(0.02, 0.02), target=(0.02, 0.02), base=(0, 0, 0), *, rot=None
):
    ee = ee or EE
    rot = rot or {}
    return TaskView(
        t=t,
        ee={s: np.asarray(p, float) for s, p in ee.items()},
        targets={s: np.asarray(p, float) for s, p in ee.items()},
        gripper=np.asarray(gripper, float),
        gripper_target=np.asarray(target, float),
        base=np.asarray(base, float),
        base_yaw=0.0,
        bodies={},
        sites={},
        joints={},
        target_rot={s: rot.get(s, np.eye(3)) @ HOME[s] for s in ("left", "right")},
        home_rot=HOME,
    )


@pytest.fixture(scope="module")
def operator() -> SimulatedOperator:
    return SimulatedOperator(MappingConfig.load())


@pytest.mark.parametrize(
    ("side", "delta", "motion"),
    [
        ("right", (0.1, 0, 0), "torque-right"),  # forward
        ("right", (-0.1, 0, 0), "torque-left"),  # back
        ("right", (0, 0, 0.1), "torque-forward"),  # up
        ("right", (0, 0, -0.1), "torque-backward"),  # down
        ("right", (0, -0.1, 0), "torque-anticlock"),  # out of the right side
        ("right", (0, 0.1, 0), "torque-clock"),  # in
        ("left", (0, 0.1, 0), "torque-anticlock"),  # out of the left side: the mirror
        ("left", (0.1, 0, 0), "torque-right"),  # forward is forward on both
    ],
)
def test_the_operator_performs_the_motion_that_moves_the_arm_toward_the_target(
    operator, side, delta, motion
) -> None:
    goal = Goal("t", ee=((side, EE[side] + np.array(delta)),))
    action = operator.decide(view(), goal)
    assert action is not None and action.sides == (side,) and action.motions == (motion,)


def test_the_largest_error_goes_first_and_a_reached_goal_needs_nothing(operator) -> None:
    goal = Goal("t", ee=(("right", EE["right"] + [0.02, 0.0, 0.09]),))
    assert operator.decide(view(), goal).motions == ("torque-forward",)  # z before x
    near = Goal("t", ee=(("right", EE["right"] + [0.005, 0.0, -0.004]),), tolerance_m=0.01)
    assert operator.decide(view(), near) is None and reached(view(), near)


def test_both_arms_sideways_at_once_is_out_on_one_patch_and_in_on_the_other(operator) -> None:
    shift = np.array([0.0, 0.2, 0.0])  # the box to the left
    goal = Goal("t", ee=tuple((s, EE[s] + shift) for s in ("left", "right")), together=True)
    action = operator.decide(view(), goal)
    assert action.sides == ("left", "right")
    assert action.motions == ("torque-anticlock", "torque-clock")
    lift = Goal("t", ee=tuple((s, EE[s] + [0, 0, 0.05]) for s in ("left", "right")), together=True)
    assert operator.decide(view(), lift).motions == ("torque-forward", "torque-forward")


def test_grippers_then_base_then_arms(operator) -> None:
    goal = Goal("t", ee=(("right", EE["right"] + [0.1, 0, 0]),), gripper=(("right", "open"),))
    assert operator.decide(view(), goal).motions == ("touch-outside",)
    assert operator.decide(view(), Goal("b", base_x=-0.5)).motions == ("pull", "pull")
    assert operator.decide(view(), Goal("b", base_x=0.5)).motions == ("push", "push")


def test_a_gripper_is_closed_on_an_object_once_its_target_is_well_inside() -> None:
    assert not gripper_done(view(gripper=(0.02, 0.0275), target=(0.02, 0.024)), "right", "close")
    assert gripper_done(view(gripper=(0.02, 0.0275), target=(0.02, 0.010)), "right", "close")
    assert gripper_done(view(gripper=(0.02, 0.001), target=(0.02, 0.0)), "right", "close")
    assert gripper_done(view(gripper=(0.02, 0.039)), "right", "open")
    assert not gripper_done(view(gripper=(0.02, 0.036)), "right", "open")


def test_the_operator_lets_go_near_the_target_and_when_the_robot_goes_the_wrong_way(
    operator,
) -> None:
    cfg = OperatorConfig()
    goal = Goal("t", ee=(("right", EE["right"] + [0.1, 0, 0]),))
    action = operator.decide(view(), goal)
    a = Attempt(action, goal, view(), cfg)
    assert a.watch(view(0.5)) == "go"
    moved = {"left": EE["left"], "right": EE["right"] + [0.097, 0, 0]}
    assert a.watch(view(2.0, moved)) == "done"
    b = Attempt(action, goal, view(), cfg)
    back = {"left": EE["left"], "right": EE["right"] + [-0.02, 0, 0]}
    assert b.watch(view(0.5, back)) == "go"  # the classifier gets its time
    assert b.watch(view(cfg.judge_after_s + 0.1, back)) == "wrong"
    c = Attempt(action, goal, view(), cfg)
    t_stuck = cfg.judge_after_s + cfg.stuck_s + 0.1
    for t in np.arange(0, t_stuck, 0.1):
        verdict = c.watch(view(float(t)))
    assert verdict == "stuck"


def _angle(r: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("axis", [(1, 0, 0), (0, -1, 0), (0, 0, 1), (1, 1, 0)])
def test_a_turned_gripper_is_turned_back_first_with_the_grab_that_undoes_it(
    operator, side, axis
) -> None:
    """A misread Grab turned a gripper 40 deg: the operator's Grab motion, through the
    mapping's class table and the side's command frame, turns it back toward home (the
    IK turns its target by exp(w dt), w in base axes); the arm's move waits."""
    turned = view(rot={side: _rot(axis, 40.0)})
    goal = Goal("t", ee=((side, EE[side] + np.array([0.1, 0, 0])),))
    action = operator.decide(turned, goal)
    assert action is not None and action.kind == "tilt" and action.sides == (side,)
    assert action.motion.startswith("grab-")
    i = action.command
    assert COMMAND_NAMES[i] in ("wx", "wy", "wz")
    table = operator.mapping.positive if action.signs[0] > 0 else operator.mapping.negative
    assert table[i] == action.motion
    cmd = np.zeros(8)
    cmd[i] = action.signs[0]
    w = twist_in_base(cmd, side)[3:]
    before = _angle(turned.target_rot[side] @ HOME[side].T)
    after = _angle(_rot(w, 5.0) @ turned.target_rot[side] @ HOME[side].T)
    assert before == pytest.approx(40.0, abs=0.01) and after < before - 2.0
    # the remaining tilt, in the command axes, is what the Grab drives down
    assert np.degrees(np.linalg.norm(tilt_error(turned, side))) == pytest.approx(40.0, abs=0.01)


def test_a_small_tilt_is_left_alone_and_a_turn_back_ends_within_half_the_tilt(operator) -> None:
    cfg = OperatorConfig()
    goal = Goal("t", ee=(("right", EE["right"] + [0.1, 0, 0]),))
    slight = view(rot={"right": _rot([1, 0, 0], 0.9 * cfg.tilt_deg)})
    assert operator.decide(slight, goal).motions == ("torque-right",)  # the arm's move
    turned = view(rot={"right": _rot([1, 0, 0], 40.0)})
    a = Attempt(operator.decide(turned, goal), goal, turned, cfg)
    assert a.watch(view(0.5, rot={"right": _rot([1, 0, 0], 30.0)})) == "go"
    assert a.watch(view(1.0, rot={"right": _rot([1, 0, 0], 0.4 * cfg.tilt_deg)})) == "done"
    b = Attempt(operator.decide(turned, goal), goal, turned, cfg)
    worse = view(cfg.judge_after_s + 0.1, rot={"right": _rot([1, 0, 0], 50.0)})
    assert b.watch(worse) == "wrong"  # turned further: the classifier misread the Grab


def test_wilson_interval_and_the_summary() -> None:
    lo, hi = wilson(18, 20)
    assert lo == pytest.approx(0.699, abs=0.002) and hi == pytest.approx(0.972, abs=0.002)
    assert wilson(0, 0) == (0.0, 1.0)
    runs = [
        {"task": "coffee", "model": "oracle", "seed": i, "success": i != 2, "time_s": 50.0 + i,
         "motions": 30, "misclassified": i, "opposite": 0, "safety_stops": 0, "failure": None,
         "redos": i % 2}
        for i in range(4)
    ]  # fmt: skip
    total = aggregate(runs)
    assert total["successes"] == 3 and total["median_time_s"] == 51.0
    assert total["misclassified"] == 6 and total["motions"] == 120 and total["redos"] == 2
