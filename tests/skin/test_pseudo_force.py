import numpy as np
import pytest

from smi_console.errors import ConfigError, ShapeError, UnknownNameError
from smi_console.sim import Scene, SceneConfig, build_spec
from smi_console.sim.probes import PalmDriver, add_palm
from smi_console.skin import (
    FRAME_WIDTH,
    K_F,
    FirmwareConfig,
    calibrate_k_f,
    modality_columns,
    pseudo_force,
)


def test_pseudo_force_sums_the_force_channels_along_the_cell_normals():
    frame = np.zeros(FRAME_WIDTH)
    frame[modality_columns("force")] = 0.1
    f = pseudo_force(frame, "right", k_f=3.0)
    np.testing.assert_allclose(f, [0.0, 0.0, 0.1 * 129])
    batch = np.stack([frame, 2 * frame])
    np.testing.assert_allclose(pseudo_force(batch, "left", k_f=3.0)[:, 2], [12.9, 25.8])


def _pressed_frames(side, loads):
    cfg = SceneConfig(kind="bench", side=side, firmware=FirmwareConfig())  # with noise
    spec = build_spec(cfg)
    add_palm(spec, side, at=(0.01, 0.0))
    scene = Scene(cfg, spec)
    drv = PalmDriver(scene.model, side)
    frames = []
    for load in loads:
        drv.force[:] = [0.0, 0.0, -load]
        for _ in range(30):
            frame = scene.step_frame(drv)[side]
        frames.append(frame)
    return np.array(frames)


@pytest.mark.parametrize("side", ["left", "right"])
def test_calibrated_k_f_maps_frames_to_the_true_pressing_force_within_5_percent(side):
    loads = np.array([4.0, 8.0, 12.0, 16.0])
    frames = _pressed_frames(side, loads)
    k_f = calibrate_k_f(frames, loads, side)
    assert k_f == pytest.approx(K_F, rel=0.05)
    np.testing.assert_allclose(pseudo_force(frames, side)[:, 2], loads, rtol=0.05)


def test_pseudo_force_rejects_bad_shapes_sides_and_empty_calibrations():
    with pytest.raises(ShapeError, match="301"):
        pseudo_force(np.zeros(300), "right")
    with pytest.raises(UnknownNameError, match="valid: left, right"):
        pseudo_force(np.zeros(301), "up")  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match=r"frames \(n, 301\) and loads \(n,\)"):
        calibrate_k_f(np.zeros((3, 301)), np.zeros(2), "right")
    with pytest.raises(ConfigError, match="no force"):
        calibrate_k_f(np.zeros((3, 301)), np.ones(3), "right")
