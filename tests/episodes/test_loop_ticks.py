"""The writer takes the live loop's real ticks: 1.5 s of TeleopLoop (the robot scene, the
simulated hands, a push on the right patch, no classifier) stored as an episode."""

from __future__ import annotations

import numpy as np
import pytest

from smi_console.control.loop import TeleopLoop
from smi_console.episodes import EpisodeMeta, EpisodeWriter, read_episode
from smi_console.sim import names
from smi_console.skin.frame import SIDES
from smi_console.sources.intents import Inject
from smi_console.sources.sim import SimSource, build_teleop_scene

pytestmark = pytest.mark.slow

TICKS = 150
JOINTS = tuple(names.arm_joint(s, i) for s in SIDES for i in range(1, 7))


def test_an_episode_stores_the_loops_ticks(tmp_path):
    scene = build_teleop_scene(seed=2)
    loop = TeleopLoop(scene, SimSource(scene, seed=2), None)
    model, data = scene.model, scene.data
    qadr = [model.jnt_qposadr[model.joint(j).id] for j in JOINTS]
    dadr = [model.jnt_dofadr[model.joint(j).id] for j in JOINTS]
    gadr = [model.jnt_qposadr[model.joint(names.gripper_joint(s)).id] for s in SIDES]
    meta = EpisodeMeta(
        task="box",
        seed=2,
        operator="default",
        model=None,
        support="elastomer",
        fps=100.0,
        joint_names=JOINTS,
        object_names=("base", "right_ee"),
    )
    writer = EpisodeWriter(tmp_path, meta)
    loop.submit(Inject(("right",), "push", 1.0, 1.0))
    snaps = []
    for i in range(TICKS):
        snap = loop.tick()
        snaps.append(snap)
        writer.add(
            t=snap.t,
            frames=snap.frames,
            probs=snap.probs,
            commands=snap.commands,
            qpos=data.qpos[qadr],
            qvel=data.qvel[dadr],
            gripper=data.qpos[gadr],
            wheels=snap.wheel,
            objects=np.stack([np.hstack(snap.base), np.hstack(snap.ee["right"])]),
            step="push" if i < 100 else "release",
        )
    ep = read_episode(writer.finish(success=True, info={"ticks": TICKS}))

    assert ep.n_frames == TICKS and ep.probs is None  # no classifier: the oracle's episode
    np.testing.assert_array_equal(ep.t, [s.t for s in snaps])
    assert np.all(np.diff(ep.t) == pytest.approx(0.01))
    np.testing.assert_array_equal(ep.frames, np.stack([s.frames for s in snaps]))
    force = ep.frames.reshape(TICKS, 2, 43, 7)[..., :3].sum((2, 3))  # (ticks, side)
    assert force[:, 1].max() > 0.1 and force[:, 0].max() < 0.1 * force[:, 1].max()  # right only
    np.testing.assert_allclose(ep.objects[:, 0, :3], [s.base[0] for s in snaps])
    np.testing.assert_allclose(ep.objects[:, 1, 3:], [s.ee["right"][1] for s in snaps])
    assert ep.summary.steps == ("push", "release") and ep.steps[-1] == "release"
