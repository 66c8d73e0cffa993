"""The console's hands (SimSource) perform the motions as the dataset generator does."""

import numpy as np
import pytest

from smi_console.control.commands import Inject
from smi_console.control.loop import TeleopLoop
from smi_console.control.sim_source import SimSource, build_teleop_scene
from smi_console.sim.operators import get_operator
from smi_console.sim.performer import Performer, Schedule, performer_scene
from smi_console.sim.scene import SceneConfig
from smi_console.skin.frame import N_CELLS

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_hands_work_on_the_patch_surface_not_on_the_mount(side):
    scene = build_teleop_scene(seed=0)
    source = SimSource(scene, seed=0)
    pos, rot = source._patch_frame(side)
    site_pos, site_rot = scene.patch_pose(side)  # at rest: sagged under gravity only
    assert np.linalg.norm(pos - site_pos) < 1e-3  # m (the mount is 18.5 mm below)
    np.testing.assert_allclose(rot, site_rot, atol=0.02)


def _touch_stats(frames: np.ndarray) -> tuple[float, float]:
    """Median total force (frame units) and loaded cells over the frames with contact."""
    f = frames.reshape(len(frames), N_CELLS, 7)[:, :, :3].sum(axis=2)
    on = f.sum(axis=1) > 0.1
    return float(np.median(f[on].sum(axis=1))), float(np.median((f[on] > 0.03).sum(axis=1)))


def test_a_live_touch_presses_like_a_generated_one():
    """A touch in the console loads one or two cells lightly, as in the training data
    (with the hands 18.5 mm too deep it loaded 3 cells at 2-3 times the force)."""
    op = get_operator("alice")
    performer = Performer(performer_scene(SceneConfig(kind="robot"), op.hand), "right")
    scene = build_teleop_scene(hand=op.hand, seed=0)
    live, generated = [], []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        params = op.draw(rng)
        generated.append(
            _touch_stats(performer.perform(Schedule("touch-outside", params), rng, 250))
        )
        source = SimSource(scene, seed=seed)
        loop = TeleopLoop(scene, source, None)
        loop.run(0.3)
        loop.submit(Inject(("right",), "touch-outside", 1.0, 2.5, operator="alice"))
        loop.run(2.5)
        live.append(_touch_stats(np.asarray(loop.history(250))[:, 1]))
    live_f, live_cells = np.median(live, axis=0)
    gen_f, gen_cells = np.median(generated, axis=0)
    assert live_cells <= 2 and gen_cells <= 2
    assert 0.5 < live_f / gen_f < 1.6, (live, generated)
