"""The operator hand: structure, mirroring, keyframes, and force-controlled pressing."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from smi_console.errors import ConfigError, SimulationError
from smi_console.sim.hand import FINGERS, Hand, HandProfile, Posture, attach_hand
from smi_console.sim.names import HAND_CONAFFINITY, HAND_CONTYPE
from smi_console.sim.operators import get_operator
from smi_console.sim.performer import Performer, Schedule, performer_scene
from smi_console.sim.scene import SceneConfig


def _hand_model(mirror: bool = False) -> tuple[mujoco.MjModel, Hand]:
    spec = mujoco.MjSpec()
    attach_hand(spec, HandProfile(), mirror=mirror)
    model = spec.compile()
    return model, Hand(model)


def _geom_positions(model: mujoco.MjModel, hand: Hand, posture: Posture) -> np.ndarray:
    data = mujoco.MjData(model)
    hand.place(data, np.zeros(3), np.array([1.0, 0, 0, 0]), posture)
    mujoco.mj_kinematics(model, data)
    return data.geom_xpos[hand.geom_ids].copy()


def test_hand_has_palm_four_three_segment_fingers_and_a_thumb_with_servos():
    model, hand = _hand_model()
    assert len(hand.actuator_ids) == 15  # 4 x 3 finger joints + thumb swing + 2 thumb joints
    assert len(hand.geom_ids) == 1 + 4 * 3 + 2
    for f in FINGERS[:4]:
        for k in range(3):
            assert model.joint(f"hand_{f}_j{k}").type == mujoco.mjtJoint.mjJNT_HINGE
    assert model.eq("hand_weld").type == mujoco.mjtEq.mjEQ_WELD
    assert model.body("hand_target").mocapid[0] >= 0


def test_hand_geoms_use_the_hand_collision_bits_only():
    model, hand = _hand_model()
    assert set(model.geom_contype[hand.geom_ids]) == {HAND_CONTYPE}
    assert set(model.geom_conaffinity[hand.geom_ids]) == {HAND_CONAFFINITY}


def test_mirrored_hand_is_the_mirror_image_for_every_posture():
    grip = Posture(np.array([0.5, 0.4, 0.3, 0.2, 0.6]), np.array([0.9, 1.0, 1.1, 1.2, 0.7]), 1.7)
    right_model, right = _hand_model(False)
    left_model, left = _hand_model(True)
    for posture in (Posture.flat(), grip):
        a = _geom_positions(right_model, right, posture)
        b = _geom_positions(left_model, left, posture)
        np.testing.assert_allclose(b, a * np.array([-1.0, 1.0, 1.0]), atol=1e-9)


def test_attach_hand_extends_existing_keyframes_so_the_scene_still_compiles():
    spec = mujoco.MjSpec.from_string(
        '<mujoco><worldbody><body name="b"><freejoint/><geom size="0.1"/></body></worldbody>'
        '<keyframe><key name="home" qpos="0 0 1 1 0 0 0"/></keyframe></mujoco>'
    )
    attach_hand(spec)
    model = spec.compile()
    assert model.key("home").qpos.shape == (model.nq,)
    with pytest.raises(SimulationError, match="already has a body"):
        attach_hand(spec)


def test_hand_profile_rejects_nonpositive_sizes():
    with pytest.raises(ConfigError, match="must be > 0"):
        HandProfile(palm_length=0.0)


@pytest.mark.parametrize("support", ["elastomer", "pla"])
def test_force_loop_holds_the_target_normal_force_on_soft_and_rigid_supports(support):
    op = get_operator("alice")
    scene = performer_scene(SceneConfig(support=support), op.hand)
    performer = Performer(scene, "right")
    params = op.draw(np.random.default_rng(1))
    performer.perform(Schedule("push", params), np.random.default_rng(1), steps=375)
    target, measured = performer.force_log.T
    # push ramps the target to 1.6 x the operator's force, then holds it
    goal = 1.6 * params.force
    held = np.flatnonzero(np.isclose(target, goal, rtol=1e-3))
    assert len(held) >= 50
    later = measured[held[10:]]  # give the loop 0.1 s after the ramp ends
    assert abs(later.mean() - goal) < 0.05 * goal, (later.mean(), goal)
    assert later.std() < 0.05 * goal
