import mink
import mujoco
import numpy as np
import pytest

from smi_console.control.ik import DualArmIK, IKConfig

DT = 0.01


@pytest.fixture()
def ik(robot_scene_factory):
    scene = robot_scene_factory()
    return DualArmIK(scene.model, scene.data)


def ee(ik, side):
    sid = mujoco.mj_name2id(ik.model, mujoco.mjtObj.mjOBJ_SITE, f"{side}_ee")
    d = ik.configuration.data
    return d.site_xpos[sid].copy(), d.site_xmat[sid].reshape(3, 3).copy()


def within_limits(ik) -> bool:
    q = ik.configuration.q
    lo, hi = ik.model.jnt_range.T
    return bool(np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9))


def test_the_ik_model_has_six_hinges_per_arm_and_matches_the_robot_end_effectors(
    robot_scene_factory,
):
    scene = robot_scene_factory()
    ik = DualArmIK(scene.model, scene.data)
    assert ik.model.nq == 12 and ik.q.shape == (2, 6)
    base = scene.model.body("base").id
    r0 = scene.data.xmat[base].reshape(3, 3)
    for side in ("left", "right"):
        world = scene.data.site(f"{side}_ee").xpos
        local = r0.T @ (world - scene.data.xpos[base])
        np.testing.assert_allclose(ee(ik, side)[0], local, atol=1e-6)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_ik_tracks_a_commanded_linear_twist_with_small_error(ik, axis):
    p0, r0 = ee(ik, "right")
    other0 = ee(ik, "left")[0]
    tw = np.zeros((2, 6))
    tw[1, axis] = 0.05  # 5 cm/s for 1 s
    errs = [ik.step(tw, DT).position_error[1] for _ in range(100)]
    p1, r1 = ee(ik, "right")
    want = np.zeros(3)
    want[axis] = 0.05
    np.testing.assert_allclose(p1 - p0, want, atol=0.004)
    assert max(errs) < 0.005
    angle = np.arccos(np.clip((np.trace(r0.T @ r1) - 1) / 2, -1, 1))
    assert angle < 0.03
    assert np.linalg.norm(ee(ik, "left")[0] - other0) < 1e-3


def test_ik_tracks_a_commanded_angular_twist_about_the_end_effector(ik):
    p0, r0 = ee(ik, "left")
    tw = np.zeros((2, 6))
    tw[0, 5] = 0.3  # yaw 0.3 rad/s for 1 s
    for _ in range(100):
        ik.step(tw, DT)
    p1, r1 = ee(ik, "left")
    rel = r1 @ r0.T  # rotation in base axes
    rotvec = mink.SO3.from_matrix(rel).log()
    np.testing.assert_allclose(rotvec, [0, 0, 0.3], atol=0.02)
    assert np.linalg.norm(p1 - p0) < 0.005


def test_joint_limits_are_never_exceeded_and_a_reversal_acts_at_once(ik):
    tw = np.zeros((2, 6))
    tw[:, 0] = 0.3  # far beyond reach, forward
    tw[:, 5] = 1.0
    for _ in range(600):
        res = ik.step(tw, DT)
        assert within_limits(ik)
        assert res.position_error.max() <= ik.config.max_lead_m + 0.01  # clamped before the step
    p_far = ee(ik, "right")[0]
    back = -tw
    for _ in range(20):
        ik.step(back, DT)
    assert ee(ik, "right")[0][0] < p_far[0] - 0.02  # moved back within 0.2 s


def _arm_distance(ik):
    data = ik.configuration.data
    ids = {
        s: [mujoco.mj_name2id(ik.model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ik.arms.arm_geoms[s]]
        for s in ("left", "right")
    }
    ft = np.zeros(6)
    return min(
        mujoco.mj_geomDistance(ik.model, data, a, b, 1.0, ft)
        for a in ids["left"]
        for b in ids["right"]
    )


@pytest.mark.parametrize("avoid", [True, False])
def test_collision_avoidance_keeps_the_arms_apart(robot_scene_factory, avoid):
    scene = robot_scene_factory()
    ik = DualArmIK(scene.model, scene.data, IKConfig(collision_avoidance=avoid))
    tw = np.zeros((2, 6))
    tw[0, 1] = -0.15  # left hand toward the right
    tw[1, 1] = +0.15  # right hand toward the left
    closest = np.inf
    for _ in range(400):
        ik.step(tw, DT)
        closest = min(closest, _arm_distance(ik))
    if avoid:
        assert closest >= ik.config.collision_min_distance - 0.003
    else:  # without the limit the same command makes them meet: the test is meaningful
        assert closest < 0.0


class _Infeasible(mink.Limit):
    def compute_qp_inequalities(self, configuration, dt):
        n = configuration.nv
        return mink.Constraint(
            G=np.vstack([np.eye(n)[:1], -np.eye(n)[:1]]), h=np.array([-1.0, -1.0])
        )


def test_a_failed_step_holds_the_last_safe_pose_and_says_why(ik):
    tw = np.zeros((2, 6))
    tw[1, 2] = 0.05
    for _ in range(10):
        assert ik.step(tw, DT).ok
    held = ik.q.copy()
    ik.limits.append(_Infeasible())
    res = ik.step(tw, DT)
    assert not res.ok and "no solution" in res.message
    np.testing.assert_array_equal(res.q, held)
    assert ik.failures == 1
    ik.limits.pop()
    assert ik.step(tw, DT).ok
