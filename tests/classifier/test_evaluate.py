import numpy as np

from smi_console.classifier.evaluate import compute_metrics, reaction_steps, step_accuracy
from smi_console.classifier.sequences import Sequences


def test_step_accuracy_is_the_mean_over_all_valid_steps_as_in_eq_11():
    pred = np.array([[0, 0, 1, 1], [2, 2, 2, 9]])
    y = np.array([1, 2])
    lengths = np.array([4, 3])  # the 9 is padding
    assert step_accuracy(pred, y, lengths) == 5 / 7


def test_reaction_time_counts_steps_from_onset_until_the_prediction_settles():
    pred = np.array([0, 0, 3, 0, 3, 3, 3, 3])
    assert reaction_steps(pred, 3, 8, onset=1) == 3  # settles at step 4
    assert reaction_steps(pred, 3, 8, onset=6) == 0
    assert reaction_steps(pred, 0, 8, onset=0) is None  # wrong at the end


def test_metrics_give_per_class_acc_confusion_and_last_step_acc():
    pred = np.array([[0, 1, 1], [0, 0, 0], [1, 1, 0]])
    seqs = Sequences(np.zeros((3, 3, 1), np.float32), np.array([1, 0, 1]), np.array([3, 3, 2]))
    m = compute_metrics(pred, seqs, ("a", "b"), onsets=[0, None, 1])
    assert m.acc == 7 / 8
    assert m.per_class_acc == {"a": 1.0, "b": 4 / 5}
    assert m.confusion == [[3, 0], [1, 4]]
    assert m.acc_last == 1.0
    assert m.with_onset == 2 and m.settled == 2
    assert m.reaction_median == 0.5  # 1 step (traj 0) and 0 steps (traj 2, onset 1)
