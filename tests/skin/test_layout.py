import numpy as np
import pytest

from smi_console.errors import InvalidFrameError, ShapeError, UnknownNameError
from smi_console.skin import FRAME_WIDTH, N_CELLS, columns_for, patch_layout, validate_frames
from smi_console.skin.layout import CELL_PITCH_M, accel_sign, neighbours


def test_patch_has_43_cells_about_the_size_of_an_open_hand():
    lay = patch_layout("right")
    assert lay.centres.shape == (N_CELLS, 3)
    w, h = lay.extent
    assert 0.17 < w < 0.22 and 0.11 < h < 0.16


def test_cells_are_hexagonally_packed():
    lay = patch_layout("right")
    counts = [len(n) for n in neighbours(lay)]
    assert max(counts) == 6  # interior cells have six neighbours
    d = np.linalg.norm(lay.centres[:, None] - lay.centres[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    assert np.allclose(d.min(axis=1), CELL_PITCH_M)


def test_left_patch_is_the_mirror_of_the_right_in_index_order():
    r, lft = patch_layout("right"), patch_layout("left")
    assert np.allclose(lft.centres[:, 0], -r.centres[:, 0])
    assert np.allclose(lft.centres[:, 1:], r.centres[:, 1:])
    assert np.allclose(lft.force_points[..., 0], -r.force_points[..., 0])
    assert np.array_equal(accel_sign("left"), [-1, 1, 1])


def test_modality_columns_partition_the_frame():
    allc = columns_for()
    assert np.array_equal(allc, np.arange(FRAME_WIDTH))
    assert len(columns_for(exclude=["force"])) == 4 * N_CELLS
    assert len(columns_for(exclude=["acceleration", "force"])) == N_CELLS
    with pytest.raises(UnknownNameError, match="valid: force, proximity, acceleration"):
        columns_for(exclude=["pressure"])


def test_validate_frames_rejects_bad_input_with_clear_messages():
    ok = np.full((5, FRAME_WIDTH), 0.5)
    assert validate_frames(ok).dtype == np.float32
    with pytest.raises(ShapeError, match="301"):
        validate_frames(np.zeros((5, 300)))
    bad = ok.copy()
    bad[2, 7] = np.nan
    with pytest.raises(InvalidFrameError, match="NaN"):
        validate_frames(bad)
    bad = ok.copy()
    bad[0, 0] = 1.5
    with pytest.raises(InvalidFrameError, match=r"\[0, 1\]"):
        validate_frames(bad)
    with pytest.raises(UnknownNameError):
        patch_layout("middle")  # type: ignore[arg-type]
