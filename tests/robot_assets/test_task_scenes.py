"""The task scenes of the paper's demonstrations (scene_coffee/box/cart.xml)."""

import mujoco
import numpy as np
import pytest

from smi_console.errors import ConfigError, UnknownNameError
from smi_console.sim import names
from smi_console.sim.scene import Scene, SceneConfig, scene_file
from smi_console.sim.task_scenes import TASKS, nominal_poses, place_objects, task_layout
from smi_console.sources.sim import build_teleop_scene

TASK_SCENES = [t for t in TASKS if t != "none"]
SIDES = ("left", "right")
G = 9.81


def _scene(task: str) -> Scene:
    return Scene(SceneConfig(kind="robot", task=task))  # type: ignore[arg-type]


def _watched(task: str) -> tuple[str, ...]:
    """Bodies that must not move at rest: the free objects and the button."""
    extra = ("button",) if task == "coffee" else ()
    return task_layout(task).object_names + extra


def _positions(scene: Scene, bodies) -> dict[str, np.ndarray]:
    return {b: scene.data.xpos[scene.model.body(b).id].copy() for b in bodies}


def _site(scene: Scene, name: str) -> np.ndarray:
    return scene.data.site_xpos[scene.model.site(name).id].copy()


def _arm(model: mujoco.MjModel, side: str) -> tuple[list[int], list[int], list[int]]:
    joints = [model.joint(names.arm_joint(side, i)) for i in range(1, 7)]
    acts = [model.actuator(names.arm_actuator(side, i)).id for i in range(1, 7)]
    return [j.qposadr[0] for j in joints], [j.dofadr[0] for j in joints], acts


def _ik(scene: Scene, side: str, target: np.ndarray, iters: int = 300) -> tuple[float, np.ndarray]:
    """Arm joints that put ``side``'s EE at ``target`` with the gripper pointing straight
    ahead (in a vertical x-z plane) and closing horizontally; the residual (m)."""
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = scene.data.qpos
    qadr, vadr, _ = _arm(m, side)
    lo, hi = m.jnt_range[[m.dof_jntid[v] for v in vadr]].T
    site, link6 = m.site(names.ee_site(side)).id, m.body(f"{side}_link6").id
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(iters):
        mujoco.mj_forward(m, d)
        rot = d.xmat[link6].reshape(3, 3)
        mujoco.mj_jacSite(m, d, jp, jr, site)
        jac = np.vstack(
            [
                jp[:, vadr],
                np.cross(rot[:, 1], [0.0, 0.0, 1.0]) @ jr[:, vadr],  # closing axis: z part
                np.cross(rot[:, 0], [0.0, 1.0, 0.0]) @ jr[:, vadr],  # finger axis: y part
            ]
        )
        err = np.concatenate([target - d.site_xpos[site], [-rot[2, 1], -rot[1, 0]]])
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(5), err)
        d.qpos[qadr] = np.clip(d.qpos[qadr] + 0.5 * step, lo, hi)
    mujoco.mj_forward(m, d)
    return float(np.linalg.norm(target - d.site_xpos[site])), d.qpos[qadr].copy()


def _move_arms(scene: Scene, goals: dict[str, np.ndarray], seconds: float) -> None:
    """Ramp the arm servos from where the arms are to ``goals`` (side -> EE target), then
    let them settle for 0.3 s."""
    arms = {s: _arm(scene.model, s) for s in goals}
    q0 = {s: scene.data.qpos[arms[s][0]].copy() for s in goals}
    q1 = {s: _ik(scene, s, t)[1] for s, t in goals.items()}
    n = round(seconds * 100)
    for k in range(1, n + 1):
        for s in goals:
            scene.data.ctrl[arms[s][2]] = q0[s] + (q1[s] - q0[s]) * k / n
        scene.step(10)
    scene.step(300)


def _set_gripper(scene: Scene, side: str, opening: float) -> None:
    scene.data.ctrl[scene.model.actuator(names.gripper_actuator(side)).id] = opening


def _finger_faces(model: mujoco.MjModel, side: str) -> tuple[float, float]:
    """Inner and outer face of a finger from the gripper's centre line at opening 0 (m)."""
    body = model.body(f"{side}_finger_a")
    geom = model.geom(int(body.geomadr[0]))
    centre = body.pos[1] + geom.pos[1]
    return float(centre - geom.size[1]), float(centre + geom.size[1])


def _grip_friction(model: mujoco.MjModel, finger_geom: int, other: int) -> float:
    """The sliding friction of a contact between two geoms, as MuJoCo mixes it."""
    p1, p2 = model.geom_priority[finger_geom], model.geom_priority[other]
    if p1 != p2:
        return float(model.geom_friction[finger_geom if p1 > p2 else other][0])
    return float(max(model.geom_friction[finger_geom][0], model.geom_friction[other][0]))


# -- the scenes -----------------------------------------------------------------------------


@pytest.mark.parametrize("task", TASK_SCENES)
def test_each_task_scene_holds_still_for_three_seconds_with_both_hands(task):
    scene = build_teleop_scene(task=task)
    m, d = scene.model, scene.data
    assert scene.sides == SIDES and m.body("left_hand") and m.body("right_hand")
    for name in task_layout(task).sites:
        m.site(name)  # every named site exists
    start = _positions(scene, _watched(task))
    qadr = [a for s in SIDES for a in _arm(m, s)[0]]
    arm0 = d.qpos[qadr].copy()
    scene.step(3000)  # raises SimulationError on any MuJoCo warning
    assert all(d.warning[i].number == 0 for i in range(mujoco.mjtWarning.mjNWARNING))
    for body, p0 in start.items():
        moved = float(np.linalg.norm(d.xpos[m.body(body).id] - p0))
        assert moved < 0.002, (body, moved)
    assert np.max(np.abs(d.qpos[qadr] - arm0)) < 0.02  # the robot holds its home pose
    assert np.linalg.norm(d.qpos[:2]) < 0.005


@pytest.mark.parametrize("task", TASK_SCENES)
def test_task_home_key_is_the_robot_home_then_the_objects_then_the_parked_hands(task):
    robot = Scene(SceneConfig(kind="robot")).model
    scene = build_teleop_scene(task=task)
    m = scene.model
    key = m.key(names.HOME_KEY)
    assert key.qpos.shape == (m.nq,) and key.ctrl.shape == (m.nu,)
    np.testing.assert_array_equal(key.qpos[: robot.nq], robot.key_qpos[0])
    np.testing.assert_array_equal(key.ctrl[: robot.nu], robot.key_ctrl[0])
    for name, pose in nominal_poses(m, task).items():
        adr = m.joint(f"{name}_free").qposadr[0]
        np.testing.assert_array_equal(key.qpos[adr : adr + 7], pose)
    for side in SIDES:  # the hands' free joints start parked, not on top of an object
        adr = m.joint(f"{side}_hand_free").qposadr[0]
        np.testing.assert_array_equal(key.qpos[adr : adr + 7], [0, 0, 2, 1, 0, 0, 0])


def test_the_default_robot_scene_is_unchanged_and_tasks_need_the_robot():
    assert SceneConfig().task == "none"
    assert scene_file(SceneConfig(kind="robot")).name == "scene.xml"
    for task in TASK_SCENES:
        assert scene_file(SceneConfig(kind="robot", task=task)).name == f"scene_{task}.xml"
    with pytest.raises(ConfigError, match="kind='robot'"):
        SceneConfig(kind="bench", task="coffee")
    with pytest.raises(UnknownNameError, match="coffee, box, cart"):
        SceneConfig(kind="robot", task="kitchen")  # type: ignore[arg-type]
    with pytest.raises(UnknownNameError, match="coffee, box, cart"):
        task_layout("none")


def _collide(a, b) -> bool:
    return bool(a.contype & b.conaffinity or b.contype & a.conaffinity)


@pytest.mark.parametrize("task", TASK_SCENES)
def test_task_objects_touch_the_grippers_but_not_the_hands_or_patches(task):
    m = build_teleop_scene(task=task).model
    finger = m.geom(int(m.body("right_finger_a").geomadr[0]))
    palm = m.geom("left_hand_palm")
    pad = m.geom(names.pad_geom("left", 0, 1))
    bodies = {m.body(b).id for b in task_layout(task).object_names + task_layout(task).fixtures}
    solid = [g for g in range(m.ngeom) if m.geom_bodyid[g] in bodies and m.geom_contype[g]]
    assert solid
    for g in map(m.geom, solid):
        assert _collide(g, finger), g.name
        assert not _collide(g, palm) and not _collide(g, pad), g.name
    for marker in ("box_goal_marker", "goal_line_marker"):
        if task in marker or (task == "cart" and marker.startswith("goal")):
            assert not m.geom(marker).contype and not m.geom(marker).conaffinity


# -- coffee --------------------------------------------------------------------------------


def test_cup_fits_the_open_gripper_and_is_light_enough_for_its_grip():
    m = _scene("coffee").model
    cup = m.geom("cup_body")
    radius, mass = float(cup.size[0]), float(m.body("cup").mass[0])
    inner, _ = _finger_faces(m, "right")
    opening = float(m.jnt_range[m.joint(names.gripper_joint("right")).id][1])
    assert 2 * radius + 2 * 0.005 < 2 * (inner + opening)  # 5 mm to spare each side
    assert 2 * radius > 2 * inner  # the closed gripper squeezes it
    finger = int(m.body("right_finger_a").geomadr[0])
    mu = _grip_friction(m, finger, cup.id)
    act = m.actuator(names.gripper_actuator("right"))
    squeeze = act.gainprm[0] * (radius - inner)  # the servo commanded closed (N)
    assert squeeze <= act.forcerange[1] == 40.0
    assert 2 * mass * G < 2 * mu * squeeze  # two fingers hold twice its weight


def test_right_gripper_picks_the_cup_up_and_holds_it():
    scene = _scene("coffee")
    m, d = scene.model, scene.data
    grasp = _site(scene, "cup_grasp")
    qadr, _, acts = _arm(m, "right")
    _, q = _ik(scene, "right", grasp + [-0.08, 0.0, 0.0])  # 8 cm short of the cup
    d.qpos[qadr] = d.ctrl[acts] = q
    _set_gripper(scene, "right", 0.04)
    scene.step(300)
    _move_arms(scene, {"right": grasp}, 1.0)
    _set_gripper(scene, "right", 0.0)
    scene.step(500)
    cup = m.body("cup").id
    z0 = d.xpos[cup][2]
    _move_arms(scene, {"right": grasp + [0.0, 0.0, 0.06]}, 1.5)
    lifted = d.xpos[cup][2] - z0
    scene.step(1000)
    assert lifted > 0.05, lifted
    assert d.xpos[cup][2] - z0 > lifted - 0.001  # slips < 1 mm/s in the grip


def test_button_presses_past_its_travel_under_a_few_newtons_and_springs_back():
    scene = _scene("coffee")
    m, d = scene.model, scene.data
    joint = m.joint("button_joint")
    travel = float(m.numeric("button_press_travel").data[0])
    end_stop = float(joint.range[1])
    spring = float(m.jnt_stiffness[joint.id])
    preload = -float(m.qpos_spring[joint.qposadr[0]]) * spring
    press_force = preload + spring * travel
    assert 2.0 <= press_force <= 5.0  # "a few N", and more than a brush
    assert 0.0 < travel < end_stop
    q = lambda: float(d.qpos[joint.qposadr[0]])  # noqa: E731
    body = m.body("button").id
    axis = d.xmat[body].reshape(3, 3) @ joint.axis
    scene.step(200)
    rest = q()
    assert abs(rest) < 5e-4  # held at its rest stop by the preload
    d.xfrc_applied[body, :3] = 2.0 * axis  # a light touch
    scene.step(300)
    assert q() - rest < travel
    d.xfrc_applied[body, :3] = 5.0 * axis  # a press
    scene.step(300)
    assert travel < q() - rest <= end_stop + 5e-4
    d.xfrc_applied[body, :3] = 0.0
    scene.step(200)
    assert q() - rest < 5e-4  # back at rest


# -- box -----------------------------------------------------------------------------------


def test_box_fits_between_the_home_grippers_and_their_squeeze_is_reachable():
    scene = _scene("box")
    m = scene.model
    half_width = float(m.geom("box_body").size[1])
    ee = {s: _site(scene, names.ee_site(s)) for s in SIDES}
    inner, outer = _finger_faces(m, "right")
    home_opening = float(scene.data.qpos[m.joint(names.gripper_joint("right")).qposadr[0]])
    # the half-open home grippers clear its faces by at least 1 cm each side
    gap = (ee["left"][1] - ee["right"][1]) / 2 - (outer + home_opening)
    assert gap - half_width > 0.01
    # its width: between the closed grippers at home, and within both arms' squeeze
    assert 2 * (half_width + outer) < ee["left"][1] - ee["right"][1]
    box = _site(scene, "box_left"), _site(scene, "box_right")
    for side, face, out in (("left", box[0], 1.0), ("right", box[1], -1.0)):
        squeeze = face + [0.0, out * (outer - 0.01), 0.0]  # fingers 1 cm into the face
        err, _ = _ik(scene, side, squeeze)
        assert err < 0.002, (side, err)


# -- cart ----------------------------------------------------------------------------------


def test_cart_rolls_under_a_push_and_its_rolling_resistance_stops_it():
    scene = _scene("cart")
    m, d = scene.model, scene.data
    cart = m.body("cart").id
    mass = float(m.body_subtreemass[cart])
    wheels = [m.joint(j) for j in task_layout("cart").joints]
    radius = float(m.geom("cart_wheel_fl_tyre").size[0])
    resistance = sum(float(m.dof_frictionloss[w.dofadr[0]]) for w in wheels) / radius
    assert 0.01 < resistance / (mass * G) < 0.04  # casters on a hard floor
    adr, vadr = m.joint("cart_free").qposadr[0], m.joint("cart_free").dofadr[0]
    x0 = d.qpos[adr]
    d.xfrc_applied[cart, 0] = 0.6 * resistance  # below the breakaway force: stays
    scene.step(2000)
    assert abs(d.qpos[adr] - x0) < 0.002
    d.xfrc_applied[cart, 0] = 15.0  # a push
    scene.step(500)
    d.xfrc_applied[cart, 0] = 0.0
    scene.step(200)
    v1 = d.qvel[vadr]
    scene.step(1000)
    v2 = d.qvel[vadr]
    assert v1 > 0.5
    decel = v1 - v2  # over 1 s
    assert 0.75 * resistance / mass < decel < 1.25 * resistance / mass
    scene.step(6000)
    assert abs(d.qvel[vadr]) < 1e-3  # stopped
    assert d.qpos[adr] - x0 > 0.5
    assert abs(d.qpos[adr + 1]) < 0.01  # rolled straight


def test_both_grippers_grasp_the_cart_handle_and_the_base_pushes_it():
    scene = _scene("cart")
    m, d = scene.model, scene.data
    handle = {s: _site(scene, f"cart_handle_{s}") for s in SIDES}
    for side in SIDES:
        qadr, _, acts = _arm(m, side)
        _, q = _ik(scene, side, handle[side] + [-0.05, 0.0, 0.0])
        d.qpos[qadr] = d.ctrl[acts] = q
        _set_gripper(scene, side, 0.04)
    scene.step(300)
    _move_arms(scene, handle, 1.0)
    for side in SIDES:
        _set_gripper(scene, side, 0.0)
    scene.step(500)
    cart = m.body("cart").id
    start, base0 = d.xpos[cart].copy(), d.qpos[:2].copy()
    wheels = [m.actuator(names.wheel_actuator(s)).id for s in SIDES]
    for k in range(40):  # ramp to 2 rad/s (0.16 m/s) and drive for 4 s
        d.ctrl[wheels] = 2.0 * min(1.0, (k + 1) / 10)
        scene.step(100)
    d.ctrl[wheels] = 0.0
    scene.step(1000)
    pushed = d.xpos[cart] - start
    driven = d.qpos[:2] - base0
    assert pushed[0] > 0.4, pushed
    assert abs(pushed[0] - driven[0]) < 0.03  # the cart went with the robot
    for side in SIDES:
        ee = _site(scene, names.ee_site(side))
        assert np.linalg.norm(ee - _site(scene, f"cart_handle_{side}")) < 0.03, side


# -- reach and placement -------------------------------------------------------------------

REACH = {
    # (arm, site, offset of the EE from the site): what each task asks of the arms
    "coffee": [
        ("right", "cup_grasp", (0.0, 0.0, 0.0)),
        ("right", "spout", (0.0, 0.0, 0.0)),
        ("left", "button_top", (-0.017, 0.0, 0.018)),  # the fingers' lowest corner 6 mm in
    ],
    "box": [
        ("left", "box_left", (0.0, 0.015, 0.0)),
        ("right", "box_right", (0.0, -0.015, 0.0)),
        ("left", "box_goal", (0.0, 0.115, 0.0)),
        ("right", "box_goal", (0.0, -0.115, 0.0)),
    ],
    "cart": [
        ("right", "item_grasp", (0.0, 0.0, 0.0)),
        ("right", "cart_bed", (0.0, 0.0, 0.05)),  # the item's centre above the bed
        ("left", "cart_handle_left", (0.0, 0.0, 0.0)),
        ("right", "cart_handle_right", (0.0, 0.0, 0.0)),
    ],
}


@pytest.mark.parametrize("task", TASK_SCENES)
def test_every_grasp_and_goal_is_within_reach_of_its_arm(task):
    scene = _scene(task)
    for side, site, offset in REACH[task]:
        err, _ = _ik(scene, side, _site(scene, site) + offset)
        assert err < 0.002, (site, side, err)


@pytest.mark.parametrize("task", TASK_SCENES)
def test_placed_objects_stay_within_their_ranges_without_penetrating_or_moving(task):
    scene = _scene(task)
    m, d = scene.model, scene.data
    nominal = nominal_poses(m, task)
    layout = task_layout(task)
    for seed in range(3):
        scene.reset()
        poses = place_objects(m, d, task, np.random.default_rng(seed))
        again = place_objects(m, d, task, np.random.default_rng(seed))
        for obj in layout.objects:
            np.testing.assert_array_equal(poses[obj.name], again[obj.name])  # per seed
            shift = poses[obj.name][:3] - nominal[obj.name][:3]
            p = obj.placement
            assert abs(shift[0]) <= p.x and abs(shift[1]) <= p.y and shift[2] == 0.0
        ids = {m.body(b).id for b in _watched(task)}
        for c in d.contact[: d.ncon]:
            if {m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]} & ids:
                assert c.dist > -0.001, (seed, c.geom1, c.geom2, c.dist)
        start = _positions(scene, _watched(task))
        scene.step(1000)
        for body, p0 in start.items():
            moved = float(np.linalg.norm(d.xpos[m.body(body).id] - p0))
            assert moved < 0.002, (seed, body, moved)
