"""The window separability check: it finds class information where it is, and only there."""

import numpy as np
import pytest

from smi_console.data.separability import separability, window_starts
from smi_console.errors import ConfigError

CLASSES = ("a", "b", "c")


def _data(n_per_class: int = 30, steps: int = 120, seed: int = 0):
    """Noise everywhere; from each trajectory's action step on, a class-specific column
    rises. So windows after the action separate the classes and windows before do not."""
    rng = np.random.default_rng(seed)
    y = np.repeat(np.arange(3), n_per_class)
    actions = rng.integers(20, 60, len(y))
    x = rng.normal(0.0, 1.0, (len(y), steps, 6)).astype(np.float32)
    for i, (c, a) in enumerate(zip(y, actions)):
        x[i, a:, c] += 3.0
    return x, y, [int(a) for a in actions]


def test_windows_from_the_action_separate_and_windows_from_the_start_do_not():
    x, y, actions = _data()
    after = separability(x, y, CLASSES, actions, [0] * len(y), anchor="action", seconds=0.1)
    before = separability(x, y, CLASSES, actions, [0] * len(y), anchor="start", seconds=0.15)
    assert after.accuracy > 0.95
    assert before.accuracy < 0.6  # chance is 1/3
    assert after.chance == pytest.approx(1 / 3)
    assert set(after.per_class) == set(CLASSES)


def test_window_starts_fall_back_to_the_onset_then_zero_and_fit_the_trajectory():
    starts = window_starts("action", 100, 30, [5, None, None, 90], [7, 8, None, 1])
    assert starts.tolist() == [5, 8, 0, 70]
    assert window_starts("end", 100, 30, [1], [1]).tolist() == [70]


def test_bad_windows_are_refused_with_the_range():
    x, y, actions = _data(n_per_class=6)
    with pytest.raises(ConfigError, match="window"):
        separability(x, y, CLASSES, actions, actions, seconds=5.0)
    with pytest.raises(ConfigError, match="anchor"):
        separability(x, y, CLASSES, actions, actions, anchor="middle")  # type: ignore[arg-type]
