import numpy as np
import pytest

from smi_console.classifier.evaluate import (
    action_starts,
    compute_metrics,
    reaction_steps,
    step_accuracy,
)
from smi_console.classifier.sequences import Sequences
from smi_console.classifier.store_io import write_evaluation
from smi_console.errors import ShapeError


def _seqs(y, lengths, steps):
    y = np.asarray(y)
    return Sequences(np.zeros((len(y), steps, 1), np.float32), y, np.asarray(lengths))


def test_step_accuracy_is_the_mean_over_all_valid_steps_as_in_eq_11():
    pred = np.array([[0, 0, 1, 1], [2, 2, 2, 9]])
    y = np.array([1, 2])
    lengths = np.array([4, 3])  # the 9 is padding
    assert step_accuracy(pred, y, lengths) == 5 / 7


def test_reaction_time_counts_steps_from_the_action_until_the_prediction_settles():
    pred = np.array([0, 0, 3, 0, 3, 3, 3, 3])
    assert reaction_steps(pred, 3, 8, start=1) == 3  # settles at step 4
    assert reaction_steps(pred, 3, 8, start=6) == 0  # settled before the action
    assert reaction_steps(pred, 0, 8, start=0) is None  # wrong at the end


def test_metrics_give_per_class_acc_confusion_and_last_step_acc():
    pred = np.array([[0, 1, 1], [0, 0, 0], [1, 1, 0]])
    m = compute_metrics(pred, _seqs([1, 0, 1], [3, 3, 2], 3), ("a", "b"), [0, None, 1])
    assert m.acc == 7 / 8
    assert m.per_class_acc == {"a": 1.0, "b": 4 / 5}
    assert m.confusion == [[3, 0], [1, 4]]
    assert m.acc_last == 1.0
    assert m.with_action == 2 and m.settled == 2 and m.action_from_onset == 0
    assert m.reaction_median == 0.5  # 1 step (traj 0, action 0) and 0 steps (traj 2, action 1)


def test_ceiling_acc_after_action_and_last_step_confusion_on_known_predictions():
    pred = np.array(
        [
            [0, 0, 1, 1],  # b, action at 1: reachable steps 1-3, right at 2-3, settles at 2
            [1, 0, 0, 1],  # a, no action step, onset 2: reachable 2-3, right at 2, wrong last
            [1, 1, 1, 0],  # b, length 3 (the 0 is padding), nothing known: all 3 reachable
        ]
    )
    m = compute_metrics(
        pred, _seqs([1, 0, 1], [4, 4, 3], 4), ("a", "b"), [1, None, None], onsets=[0, 2, None]
    )
    assert m.acc == 7 / 11
    assert m.ceiling == 8 / 11
    assert m.acc_after_action == 6 / 8
    assert m.acc_last == 2 / 3
    assert m.confusion_last == [[0, 1], [0, 2]]
    assert m.confusion == [[2, 2], [2, 5]]
    assert m.per_class_ceiling == {"a": 2 / 4, "b": 6 / 7}
    assert (m.n_steps, m.n_steps_after_action) == (11, 8)
    assert (m.with_action, m.action_from_onset, m.settled) == (2, 1, 1)
    assert (m.reaction_median, m.reaction_mean, m.reaction_p90) == (1.0, 1.0, 1.0)
    assert "confusion_last" not in m.summary() and m.summary()["ceiling"] == 8 / 11


def test_reaction_statistics_are_steps_from_the_action_step_not_the_onset():
    steps = 20
    settle_at = [3, 9, 15]  # right from here to the end
    pred = np.array([[0] * s + [1] * (steps - s) for s in settle_at])
    m = compute_metrics(
        pred, _seqs([1, 1, 1], [steps] * 3, steps), ("a", "b"), [2, 5, 5], onsets=[0, 0, 0]
    )
    # reactions from the action steps 2, 5, 5: 1, 4 and 10 steps (from the onsets: 3, 9, 15)
    assert m.reaction_median == 4.0 and m.reaction_mean == 5.0
    assert m.reaction_p90 == pytest.approx(np.percentile([1, 4, 10], 90))  # 8.8
    assert m.ceiling == (18 + 15 + 15) / 60
    assert m.acc_after_action == (17 + 11 + 5) / 48
    assert m.action_from_onset == 0


def test_unknown_action_steps_fall_back_on_the_onset_then_on_every_step():
    starts, source = action_starts(3, [None, 4, None], [2, 1, None])
    assert starts.tolist() == [2, 4, 0] and source.tolist() == [1, 2, 0]
    pred = np.ones((2, 10), dtype=np.int64)
    seqs = _seqs([1, 1], [10, 10], 10)
    none_known = compute_metrics(pred, seqs, ("a", "b"))
    assert none_known.ceiling == 1.0 and none_known.acc_after_action == none_known.acc == 1.0
    assert none_known.with_action == 0 and none_known.reaction_median is None
    onset_only = compute_metrics(pred, seqs, ("a", "b"), None, onsets=[5, None])
    assert onset_only.ceiling == 15 / 20
    assert (onset_only.with_action, onset_only.action_from_onset) == (1, 1)
    with pytest.raises(ShapeError, match="one start step per trajectory"):
        compute_metrics(pred, seqs, ("a", "b"), [1])


def test_the_evaluation_folder_holds_both_confusion_matrices(tmp_path):
    import json

    pred = np.array([[0, 1, 1], [0, 0, 1]])
    m = compute_metrics(pred, _seqs([1, 0], [3, 3], 3), ("a", "b"), [1, 0])
    paths = write_evaluation(tmp_path, m)
    last = json.loads(paths["confusion_last_json"].read_text())
    assert last["counts"] == [[0, 1], [0, 1]] and last["rows"] == "true"
    assert json.loads(paths["confusion_json"].read_text())["counts"] == [[2, 1], [1, 2]]
    assert paths["confusion_last_png"].stat().st_size > 1000
    metrics = json.loads(paths["metrics"].read_text())
    assert metrics["ceiling"] == 5 / 6 and metrics["acc_after_action"] == 4 / 5
