import numpy as np
import pytest

from smi_console.control.frames import command_rotation, twist_in_base

FWD, LEFT, UP = np.eye(3)


@pytest.mark.parametrize(
    ("cmd", "right", "left"),
    [
        ([1, 0, 0], FWD, FWD),  # torque right: forward on both sides (mirror keeps forward)
        ([0, 1, 0], UP, UP),  # torque forward (up the patch): up
        ([0, 0, 1], -LEFT, LEFT),  # anticlock: out of the robot, toward that side's operator
    ],
)
def test_linear_commands_point_the_documented_way_on_each_side(cmd, right, left):
    c = np.r_[cmd, 0, 0, 0]
    np.testing.assert_allclose(twist_in_base(c, "right")[:3], right)
    np.testing.assert_allclose(twist_in_base(c, "left")[:3], left)


def test_command_frames_are_rotations_and_the_left_one_is_the_mirror_image():
    av, aw = command_rotation("right")
    np.testing.assert_allclose(av.T @ av, np.eye(3))
    assert np.linalg.det(av) == pytest.approx(1.0)
    lv, lw = command_rotation("left")
    m = np.diag([1, -1, 1])
    np.testing.assert_allclose(lv, m @ av)
    # a rotation of the right arm, mirrored, is the left arm's rotation: R_l = M R_r M
    w = np.array([0.3, -0.2, 0.5])
    wr, wl = aw @ w, lw @ w

    def rot(v):
        th = np.linalg.norm(v)
        k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / th
        return np.eye(3) + np.sin(th) * k + (1 - np.cos(th)) * k @ k

    np.testing.assert_allclose(rot(wl), m @ rot(wr) @ m, atol=1e-12)
