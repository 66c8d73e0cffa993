import numpy as np
import pytest

from smi_console.errors import UnknownNameError
from smi_console.sim import Scene, SceneConfig, build_spec, support_config
from smi_console.sim.probes import PalmDriver, add_palm
from smi_console.skin import FirmwareConfig


def _deflection(scene, side, p0, r0):
    p, r = scene.patch_pose(side)
    shift = np.linalg.norm(p - p0)
    tilt = np.degrees(np.arccos(np.clip((np.trace(r0.T @ r) - 1) / 2, -1, 1)))
    return shift * 1000, tilt  # mm, degrees


def _press_push_release(support):
    cfg = SceneConfig(kind="bench", support=support, firmware=FirmwareConfig(noise=False))
    spec = build_spec(cfg)
    add_palm(spec, "right", at=(0.04, 0.0))  # off centre: the press also tilts the patch
    scene = Scene(cfg, spec)
    drv = PalmDriver(scene.model, "right")
    scene.step(300)  # settle under its own weight first
    p0, r0 = scene.patch_pose("right")
    drv.force[:] = [5.0, 0.0, -15.0]  # a firm palm press with a sideways push
    scene.step(500, drv)
    loaded = _deflection(scene, "right", p0, r0)
    drv.force[:] = [0.0, 0.0, 3.0]  # let go: pull the palm away
    scene.step(600, drv)
    released = _deflection(scene, "right", p0, r0)
    return loaded, released


def test_elastomer_deflects_millimetres_and_tilts_degrees_under_a_press_and_springs_back():
    (shift, tilt), (back_shift, back_tilt) = _press_push_release("elastomer")
    assert 2.0 < shift < 6.0  # mm
    assert 2.0 < tilt < 6.0  # degrees
    assert back_shift < 0.1 and back_tilt < 0.1


def test_pla_support_moves_well_under_a_tenth_of_a_millimetre_and_degree():
    (shift, tilt), (back_shift, back_tilt) = _press_push_release("pla")
    assert shift < 0.03 and tilt < 0.03
    assert back_shift < 0.01 and back_tilt < 0.01


def test_supports_are_applied_to_every_patch_of_the_robot():
    for support in ("elastomer", "pla"):
        model = Scene(SceneConfig(kind="robot", support=support)).model
        k = support_config(support).normal_stiffness
        for side in ("left", "right"):
            assert model.jnt_stiffness[model.joint(f"{side}_support_tz").id] == k


def test_unknown_support_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match="valid: elastomer, pla"):
        support_config("steel")


@pytest.mark.parametrize("kind", ["bench", "robot"])
def test_a_reset_scene_starts_at_rest_without_a_sag_transient(kind):
    scene = Scene(SceneConfig(kind=kind, firmware=FirmwareConfig(noise=False)))
    side = scene.sides[-1]
    p0, _ = scene.patch_pose(side)
    if kind == "robot":
        scene.data.ctrl[:] = scene.model.key_ctrl[0]
    first = scene.readout(side).accelerations(scene.data)
    scene.step(100)
    later = scene.readout(side).accelerations(scene.data)
    p1, _ = scene.patch_pose(side)
    assert np.abs(later - first).max() < 0.05  # m/s^2
    assert np.linalg.norm(p1 - p0) < 2e-5  # m: already at the sagged rest pose
