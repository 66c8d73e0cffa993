import mujoco
import pytest

from smi_console.errors import UnknownNameError
from smi_console.sim import Scene, SceneConfig, names

_TYPES = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
}


def _missing(model, table):
    return [
        (kind, n)
        for kind, ns in table.items()
        for n in ns
        if mujoco.mj_name2id(model, _TYPES[kind], n) < 0
    ]


def test_robot_has_every_contract_name():
    model = Scene(SceneConfig(kind="robot")).model
    assert _missing(model, names.robot_names()) == []
    for side in ("left", "right"):
        assert _missing(model, names.patch_names(side)) == []
    assert model.key(names.HOME_KEY).id == 0


@pytest.mark.parametrize("side", ["left", "right"])
def test_bench_has_every_patch_name_of_its_side(side):
    model = Scene(SceneConfig(kind="bench", side=side)).model
    assert _missing(model, names.patch_names(side)) == []


def test_robot_actuators_are_position_on_arms_and_grippers_and_velocity_on_wheels():
    model = Scene(SceneConfig(kind="robot")).model
    for side in ("left", "right"):
        for n in [names.arm_actuator(side, i) for i in range(1, 7)] + [
            names.gripper_actuator(side)
        ]:
            a = model.actuator(n)
            assert -a.biasprm[1] == a.gainprm[0] > 0  # position servo: bias = -kp q
        w = model.actuator(names.wheel_actuator(side))
        assert -w.biasprm[2] == w.gainprm[0] > 0  # velocity servo: bias = -kv qdot
    assert model.nu == 16


def test_hand_collision_bits_touch_pads_only():
    model = Scene(SceneConfig(kind="robot")).model
    for g in range(model.ngeom):
        hits = (names.HAND_CONTYPE & model.geom_conaffinity[g]) or (
            model.geom_contype[g] & names.HAND_CONAFFINITY
        )
        name = model.geom(g).name
        is_patch = name.endswith("_plate") or "_cell" in name
        assert bool(hits) == is_patch, name


def test_name_helpers_reject_unknown_sides_cells_and_pads():
    with pytest.raises(UnknownNameError, match="valid: left, right"):
        names.patch_body("centre")
    with pytest.raises(UnknownNameError, match="valid: 0, 1, 2"):
        names.cell_site("left", 43)
    with pytest.raises(UnknownNameError, match="valid: 1, 2, 3"):
        names.pad_geom("left", 0, 0)
    with pytest.raises(UnknownNameError, match="tx, ty, tz"):
        names.support_joint("left", "q")
    assert names.pad_geom("right", 7, 2) == "right_cell07_f2"
