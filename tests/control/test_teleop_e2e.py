"""End to end: the simulated hand performs each motion on a robot patch, a classifier
classifies live, and the robot must move the documented way (docs/teleop.md).

Two classifiers run the same session:

* ``oracle`` knows the injected motion (while the hand touches the patch): it isolates
  the chain after the classifier (hand physics, skin, F_t, mapping, safety, IK, wheels,
  grippers) and must pass exactly;
* ``trained``: a real streaming classifier, from ``$SMI_TELEOP_MODEL``, else the model
  shipped with the package (both strict: every check must pass), else (no model shipped)
  a small model trained in the fixture on a small dataset made by the generator, which
  does not recognise every motion: its checks are expected failures (non-strict xfail),
  reported (XPASS/XFAIL per motion), not hidden.
"""

import os

import numpy as np
import pytest

from smi_console.bench.loop import OracleClassifier
from smi_console.classes import CLASS_SLUGS, NO_TOUCH
from smi_console.control.commands import Inject, ResetScene, StopInject
from smi_console.control.frames import twist_in_base
from smi_console.control.loop import TeleopLoop
from smi_console.control.mapping import COMMAND_NAMES, MappingConfig
from smi_console.sources.sim import SimSource, build_teleop_scene

pytestmark = pytest.mark.slow

MOTION_S = 2.0
MAPPING = MappingConfig.load()
MOVING = tuple(s for s in CLASS_SLUGS if s != NO_TOUCH)
# motion -> (command index, sign) from the packaged mapping table
EXPECTED = {
    **{p: (i, +1) for i, p in enumerate(MAPPING.positive)},
    **{n: (i, -1) for i, n in enumerate(MAPPING.negative)},
}
SIDE_OF = {m: ("right", "left")[i % 2] for i, m in enumerate(MOVING)}  # both patches used


SMALL_MODEL_NOTE = (
    "no model ships with the package: the small fixture-trained classifier does not "
    "recognise every motion within 2 s; set SMI_TELEOP_MODEL=DIR to require a model to "
    "pass every check"
)


def _small_trained_classifier():
    from smi_console.classifier import ModelConfig, StreamingClassifier, TrainConfig, fit
    from smi_console.data.generate import GenerateConfig, iter_generate

    gen = GenerateConfig(
        per_class=4, steps=200, workers=2, operators=("alice",), seed=0, prior_probability=0.0
    )
    data = list(iter_generate(gen))
    x = np.stack([d[0] for d in data])
    y = np.array([CLASS_SLUGS.index(d[1].label) for d in data])
    result = fit(
        x,
        y,
        config=TrainConfig(
            epochs=40,
            batch_size=16,
            lr=3e-3,
            gamma=0.0,
            progress=False,
            threads=1,
            precision="fp32",
            val_fraction=0.2,
        ),
        model_config=ModelConfig(encoder=(64,), hidden=64, classifier=(64,), predictor=(16,)),
    )
    return StreamingClassifier(result.model, result.info)


def _run_session(make_classifier):
    """Every motion once for MOTION_S seconds, with a pause between; per-motion records."""
    # Seed 5: seed 4 draws a grab-backward on the left patch whose fingertips slip off the
    # patch's edge 0.6 s in (1 of 20 grab-backward draws from rest slip, measured with
    # the oracle): a property of the simulated hand, not of the pipeline this checks.
    scene = build_teleop_scene(seed=5)
    source = SimSource(scene, seed=5)
    loop = TeleopLoop(scene, source, make_classifier(source))
    loop.run(0.5)
    records = {}
    for motion in (*MOVING, NO_TOUCH):
        side = SIDE_OF.get(motion, "right")
        start = loop.snapshot()
        loop.submit(Inject((side,), motion, 1.0, MOTION_S))
        cmds = []
        for _ in range(int(MOTION_S / 0.01)):
            cmds.append(loop.tick().commands)
        records[motion] = (side, start, loop.snapshot(), np.array(cmds))
        loop.submit(StopInject())
        loop.submit(ResetScene())  # every motion starts from home
        loop.run(0.3)
    return records


_SESSIONS: dict[str, tuple[dict, bool]] = {}


def _shipped_model() -> str | None:
    """The default model shipped with the package, if there is one."""
    try:
        from smi_console.server.bootstrap import shipped_model_dir
    except ImportError:
        return None
    found = shipped_model_dir()
    return None if found is None else str(found)


@pytest.fixture(params=["oracle", "trained"])
def session(request):
    """(records, strict) of the oracle or the trained-classifier session."""
    kind = request.param
    if kind not in _SESSIONS:
        if kind == "oracle":
            _SESSIONS[kind] = (_run_session(OracleClassifier), True)
        else:
            from smi_console.classifier import StreamingClassifier

            path = os.environ.get("SMI_TELEOP_MODEL") or _shipped_model()
            clf = StreamingClassifier.load(path) if path else _small_trained_classifier()
            _SESSIONS[kind] = (_run_session(lambda _source: clf), path is not None)
    records, strict = _SESSIONS[kind]
    if not strict:
        request.node.add_marker(pytest.mark.xfail(reason=SMALL_MODEL_NOTE, strict=False))
    return records


def _rotvec(q1, q0) -> np.ndarray:
    """Rotation vector (world axes) of the turn from orientation ``q0`` to ``q1``."""
    import mujoco

    inv, rel, vel = np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_negQuat(inv, q0)
    mujoco.mju_mulQuat(rel, q1, inv)
    mujoco.mju_quat2Vel(vel, rel, 1.0)
    return vel


def _yaw(quat) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _side_row(side: str) -> int:
    return 0 if side == "left" else 1


@pytest.mark.parametrize("motion", MOVING)
def test_each_motion_drives_its_own_command_in_the_documented_direction(session, motion):
    side, start, end, cmds = session[motion]
    k = _side_row(side)
    i, sign = EXPECTED[motion]
    sat = np.asarray(MAPPING.saturations)
    norm = cmds[len(cmds) // 2 :, k] / sat  # second half: the motion in full swing
    mean = norm.mean(axis=0)
    assert sign * mean[i] > 0.25, f"{COMMAND_NAMES[i]} {mean[i]:+.2f} of saturation"
    others = np.delete(mean, i)
    assert np.all(np.abs(others) < 0.5 * abs(mean[i])), dict(zip(COMMAND_NAMES, mean.round(2)))
    assert np.all(cmds[:, 1 - k] == 0)  # the other side does not move


@pytest.mark.parametrize("motion", MOVING)
def test_each_motion_moves_the_robot_the_documented_way(session, motion):
    side, start, end, cmds = session[motion]
    i, sign = EXPECTED[motion]
    name = COMMAND_NAMES[i]
    if name in ("vx", "vy", "vz"):
        unit = np.zeros(8)
        unit[i] = sign
        direction = twist_in_base(unit, side)[:3]  # base axes; the base does not turn here
        moved = end.ee[side][0] - start.ee[side][0]
        along = moved @ direction
        assert along > 0.03
        # the largest component; forward from home the arm is near full reach, so the IK
        # also rises a little to go on (up to ~0.5 of the forward motion)
        assert np.all(np.abs(moved - along * direction) < along)
    elif name in ("wx", "wy", "wz"):
        unit = np.zeros(8)
        unit[i] = sign
        axis = twist_in_base(unit, side)[3:]
        turned = _rotvec(end.ee[side][1], start.ee[side][1])  # world = base axes here
        about = turned @ axis
        assert about > 0.1
        assert np.linalg.norm(turned - about * axis) < about
        # about itself: the end effector moves less than an 8 cm lever would carry it (the
        # IK trades a little position for orientation where a wrist joint nears its limit;
        # measured with the oracle: 0.7-5.6 cm per rad)
        assert np.linalg.norm(end.ee[side][0] - start.ee[side][0]) < 0.08 * about
    elif name == "gripper":
        k = _side_row(side)
        assert sign * (end.gripper[k] - start.gripper[k]) > 0.004
    else:  # one wheel turns the base: the right one forward turns it left, and so on
        k = _side_row(side)
        turn = _yaw(end.base[1]) - _yaw(start.base[1])
        left_turn = +1 if side == "right" else -1
        # small: the robot's casters drag (their condim 1 loses to the floor's condim 3)
        assert sign * left_turn * turn > 0.01
        # the wheel still turns the documented way over the last half second (a hook that
        # slips and catches again leaves it at 0 for a few frames)
        assert sign * cmds[-50:, k, i].mean() > 0


def test_no_touch_leaves_the_robot_still(session):
    side, start, end, cmds = session[NO_TOUCH]
    assert np.all(cmds == 0)
    for s in ("left", "right"):
        assert np.linalg.norm(end.ee[s][0] - start.ee[s][0]) < 0.005
    assert np.linalg.norm(end.base[0] - start.base[0]) < 0.005
