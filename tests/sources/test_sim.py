"""The console's hands (SimSource) perform the motions as the dataset generator does."""

import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.control.commands import Inject
from smi_console.control.loop import TeleopLoop
from smi_console.sim.hand import Hand
from smi_console.sim.operators import MotionParams, get_operator
from smi_console.sim.performer import Performer, Schedule, performer_scene
from smi_console.sim.scene import SceneConfig
from smi_console.skin.frame import N_CELLS, SIDES
from smi_console.sources.sim import SimSource, build_teleop_scene, hand_name

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_hands_work_on_the_patch_surface_not_on_the_mount(side):
    scene = build_teleop_scene(seed=0)
    source = SimSource(scene, seed=0)
    pos, rot = source._patch_frame(side)
    site_pos, site_rot = scene.aim_patch_pose(side)  # at rest: sagged under gravity only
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


def _record_targets(hand) -> list:
    """Wrap ``hand.set_target`` so every mocap target it sets is kept (pos + quat)."""
    seen, set_target = [], hand.set_target

    def record(data, pos, quat):
        seen.append(np.r_[pos, quat])
        set_target(data, pos, quat)

    hand.set_target = record
    return seen


MOTIONS_AND_POKE = [*CLASS_SLUGS, "poke"]


@pytest.mark.parametrize(
    "side, slug",
    [("right", s) for s in MOTIONS_AND_POKE]
    + [("left", s) for s in ("torque-clock", "grab-left", "pull")],
)
def test_an_injection_runs_the_generators_performance(side, slug):
    """The console's path (SimSource.play, ticked as the live loop ticks it) and the
    generator's (Performer.perform) give the same hand targets and the same frames for the
    same schedule and seed; the only difference is that the console's patch frame rides on
    the robot's mount, which settles by ~1e-7 m, and contact physics amplifies that later."""
    op = get_operator("alice")
    scene = build_teleop_scene(hand=op.hand, seed=0)
    params = op.draw(np.random.default_rng(3))
    if slug == "poke":
        params = MotionParams(force=3.0, offset=(0.0, 0.01))
    steps, spf = 100, scene.config.steps_per_frame

    scene.reset(seed=11)
    performer = Performer(scene, side, hand=Hand(scene.model, hand_name(side)))
    targets_gen = _record_targets(performer.hand)
    generated = performer.perform(Schedule(slug, params), np.random.default_rng(7), steps, warmup=0)

    scene.reset(seed=11)
    source = SimSource(scene)
    targets_live = _record_targets(source.hands[side])
    source.play(side, Schedule(slug, params), np.random.default_rng(7), scene.time)
    live = []
    for _ in range(steps):
        source.begin(scene.time)
        scene.step(spf)
        live.append(source.read(scene.time).values[SIDES.index(side)])
    live = np.asarray(live)

    # Over the first 0.1 s both hands follow the same targets and the patches report the
    # same frames (to 1e-8 m before a contact, within 1 mm once the force loop closes on
    # contact forces that the mount's tiny motion perturbs); contact chaos then amplifies
    # that, so the whole run is compared by its total force.
    first = 10
    np.testing.assert_allclose(
        np.asarray(targets_live)[:first], np.asarray(targets_gen)[:first], atol=1e-3
    )  # m and quaternion units
    diff = np.abs(live[:first] - generated[:first])  # of full scale
    assert np.percentile(diff, 99) < 0.01  # a proximity ray grazing a fingertip may flip
    force = [f.reshape(steps, N_CELLS, 7)[:, :, :3].sum() for f in (generated, live)]
    assert abs(force[1] - force[0]) <= 0.2 * max(force[0], 1.0)
