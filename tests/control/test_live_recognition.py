"""The shipped model recognises the motions live, from rest, soon after they act.

Each of the 17 motions is injected from rest into the console's live loop (the robot
scene, the simulated hands, the shipped classifier streaming both patches); the injected
class must be the argmax within 0.5 s of the action's start (the schedule's
``action_frame``) and stay so to the end of a 2.5 s injection, for at least 15 of 17.
Measured with the shipped model (the default data plus one round of trick 3: 24 no-touch
recordings from rest): 15 of 17 within 0.5 s of the action (median 0.14 s; no-touch is
recognised from rest), push at 0.69 s and pull at 1.83 s (a hooking pull loads ~2.5 N and
reads as no-touch first). The previous model: 15 of 17, push at 1.07 s, no-touch never
(it said pull while nothing touched).
"""

import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.classifier import StreamingClassifier
from smi_console.control.commands import Inject, ResetScene, StopInject
from smi_console.control.loop import TeleopLoop
from smi_console.server.bootstrap import shipped_model_dir
from smi_console.skin.frame import SIDES
from smi_console.sources.sim import SimSource, build_teleop_scene

pytestmark = pytest.mark.slow

INJECT_S = 2.5
WITHIN_S = 0.5


def test_each_motion_is_recognised_within_half_a_second_of_its_action():
    model = shipped_model_dir()
    if model is None:
        pytest.skip("no model ships with this installation")
    scene = build_teleop_scene(seed=4)
    source = SimSource(scene, seed=4)
    loop = TeleopLoop(scene, source, StreamingClassifier.load(model))
    loop.run(0.5)
    late = {}
    for k, motion in enumerate(CLASS_SLUGS):
        side = SIDES[(k + 1) % 2]  # both patches, alternating
        loop.submit(Inject((side,), motion, 1.0, INJECT_S))
        preds = []
        for i in range(int(INJECT_S * 100)):
            loop.tick()
            if i == 0:
                action = source._play[side].performance.schedule.action_frame
            preds.append(int(np.argmax(loop.probs[SIDES.index(side)])))
        wrong = np.flatnonzero(np.asarray(preds) != CLASS_SLUGS.index(motion))
        settled = int(wrong[-1]) + 1 if wrong.size else 0
        if wrong.size and (wrong[-1] == len(preds) - 1 or settled > action + WITHIN_S * 100):
            late[motion] = (settled - action) / 100
        loop.submit(StopInject())
        loop.submit(ResetScene())
        loop.run(0.3)
    assert len(late) <= 2, f"recognised late or not at all (s after the action): {late}"
