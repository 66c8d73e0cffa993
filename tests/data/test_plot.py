"""The dataset figure: representatives, modality images, the PNG."""

from __future__ import annotations

import numpy as np
import pytest

from smi_console.data.plot import modality_images, plot_dataset, representatives
from smi_console.errors import ShapeError


def test_modality_images_sum_force_points_and_remove_the_acceleration_offset():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 0.3, (50, 301)).astype(np.float32)
    x.reshape(50, 43, 7)[:, :, 4:] += 0.5  # a constant (gravity-like) offset
    img = modality_images(x)
    cells = x.reshape(50, 43, 7)
    np.testing.assert_allclose(img["force"], cells[:, :, :3].sum(axis=2).T, rtol=1e-6)
    np.testing.assert_allclose(img["proximity"], cells[:, :, 3].T)
    assert img["acceleration"].shape == (43, 50)
    assert np.median(img["acceleration"]) < 0.3  # offset gone, only deviations remain


def test_representative_is_the_trajectory_nearest_its_class_mean():
    rng = np.random.default_rng(1)
    X = rng.uniform(0, 1, (7, 20, 301)).astype(np.float32)
    y = np.array([0, 0, 0, 3, 3, 3, 3])
    X[1] = X[[0, 2]].mean(axis=0)  # trajectory 1 sits exactly between the other two
    reps = representatives(X, y)
    assert reps[0] == 1 and reps[3] in (3, 4, 5, 6)


def test_plot_dataset_writes_one_row_per_class(tmp_path):
    rng = np.random.default_rng(2)
    X = rng.uniform(0, 1, (6, 40, 301)).astype(np.float32)
    y = np.array([0, 0, 5, 5, 16, 16])
    out = tmp_path / "d.png"
    drawn = plot_dataset((X, y), out)
    assert set(drawn) == {"torque-left", "torque-anticlock", "no-touch"}
    assert out.stat().st_size > 10_000
    with pytest.raises(ShapeError):
        plot_dataset((X[:, :, :300], y), tmp_path / "bad.png")
