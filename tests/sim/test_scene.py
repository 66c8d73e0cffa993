import itertools

import mujoco
import numpy as np
import pytest

from smi_console.errors import ConfigError, SimulationError, UnknownNameError
from smi_console.sim import Scene, SceneConfig, build_spec, names
from smi_console.sim.probes import PalmDriver, add_palm
from smi_console.skin import FRAME_WIDTH

ALL_SCENES = [
    SceneConfig(kind="bench", support=s, side=side)
    for s, side in itertools.product(("elastomer", "pla"), ("left", "right"))
] + [SceneConfig(kind="robot", support=s) for s in ("elastomer", "pla")]


@pytest.mark.parametrize("config", ALL_SCENES, ids=lambda c: f"{c.kind}-{c.support}-{c.side}")
def test_every_scene_steps_one_second_with_random_controls_without_warnings(config):
    scene = Scene(config)
    rng = np.random.default_rng(0)
    m, d = scene.model, scene.data
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    patches = [m.body(names.patch_body(s)).id for s in scene.sides]
    start = {s: scene.patch_pose(s)[0] for s in scene.sides}
    moved = dict.fromkeys(scene.sides, 0.0)
    for _ in range(10):  # new random controls and loads every 100 ms
        d.ctrl[:] = rng.uniform(lo, hi)  # the bench has no actuators
        # A hand's worth of load on each patch: up to 5 N per axis, 0.1 N m per axis.
        d.xfrc_applied[patches, :3] = rng.uniform(-5.0, 5.0, (len(patches), 3))
        d.xfrc_applied[patches, 3:] = rng.uniform(-0.1, 0.1, (len(patches), 3))
        frames = [scene.step_frame() for _ in range(10)]
        for s in scene.sides:
            moved[s] = max(moved[s], float(np.linalg.norm(scene.patch_pose(s)[0] - start[s])))
    assert all(d.warning[i].number == 0 for i in range(mujoco.mjtWarning.mjNWARNING))
    assert set(frames[-1]) == set(scene.sides)
    for frame in frames[-1].values():
        assert frame.shape == (FRAME_WIDTH,) and frame.dtype == np.float32
        assert np.all((frame >= 0) & (frame <= 1))
    assert np.all(np.isfinite(d.qpos))
    if config.kind == "bench":  # the loads really move the patch on its support
        limit = (5e-4, 0.01) if config.support == "elastomer" else (1e-7, 5e-5)  # m
        for s in scene.sides:
            assert limit[0] < moved[s] < limit[1], (s, moved[s])


def test_robot_scene_has_both_patches_and_bench_one():
    assert Scene(SceneConfig(kind="robot")).sides == ("left", "right")
    assert Scene(SceneConfig(kind="bench", side="left")).sides == ("left",)


def test_robot_stays_near_home_with_home_controls():
    scene = Scene(SceneConfig(kind="robot"))
    q0 = scene.data.qpos.copy()
    scene.data.ctrl[:] = scene.model.key_ctrl[0]
    scene.step(1000)
    arm = [
        scene.model.joint(names.arm_joint(s, i)).qposadr[0]
        for s in ("left", "right")
        for i in range(1, 7)
    ]
    assert np.max(np.abs(scene.data.qpos[arm] - q0[arm])) < 0.02  # rad
    base_xy = scene.data.qpos[:2]
    assert np.linalg.norm(base_xy) < 0.005  # m: the base does not creep


def test_a_diverging_simulation_raises_instead_of_resetting_silently(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    # A rigid PLA mount diverges with implicitfast at 1 ms (the scenes use "discrete").
    cfg = SceneConfig(kind="bench", support="pla")
    spec = build_spec(cfg)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    add_palm(spec, "right")
    scene = Scene(cfg, spec)
    driver = PalmDriver(scene.model, "right")
    driver.force[:] = [2.0, 0.0, -10.0]
    with pytest.raises(SimulationError, match="mjWARN_BADQACC"):
        scene.step(500, driver)


def test_the_discrete_integrator_keeps_the_same_press_on_pla_stable():
    cfg = SceneConfig(kind="bench", support="pla")
    spec = build_spec(cfg)
    add_palm(spec, "right")
    scene = Scene(cfg, spec)
    driver = PalmDriver(scene.model, "right")
    driver.force[:] = [2.0, 0.0, -10.0]
    scene.step(500, driver)
    assert scene.readout("right").pad_forces(scene.data).sum() == pytest.approx(10.0, rel=0.02)


def test_bad_scene_options_raise_errors_listing_the_valid_values():
    with pytest.raises(UnknownNameError, match="valid: elastomer, pla"):
        SceneConfig(support="foam")  # type: ignore[arg-type]
    with pytest.raises(UnknownNameError, match="valid: bench, robot"):
        SceneConfig(kind="arm")  # type: ignore[arg-type]
    with pytest.raises(UnknownNameError, match="valid: left, right"):
        SceneConfig(side="middle")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="10 ms"):
        SceneConfig(timestep=0.003)
    with pytest.raises(UnknownNameError, match="valid: right"):
        Scene(SceneConfig(side="right")).readout("left")


def test_build_spec_leaves_the_scene_open_for_attached_bodies():
    spec = build_spec(SceneConfig())
    body = spec.worldbody.add_body(name="probe", pos=[0, -0.2, 1.0])
    body.add_freejoint()
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.02, 0.02, 0.02],
        contype=names.HAND_CONTYPE,
        conaffinity=names.HAND_CONAFFINITY,
    )
    scene = Scene(SceneConfig(), spec)
    assert scene.model.body("probe").id > 0
    assert scene.model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
