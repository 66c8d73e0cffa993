import threading

import numpy as np
import pytest
import torch

from smi_console.classifier.model import ContactLSTM, ModelConfig
from smi_console.classifier.synthetic import synthetic_dataset
from smi_console.classifier.train import TrainConfig, train_batch
from smi_console.classifier.trainer import fit
from smi_console.errors import ConfigError, InvalidFrameError, ModelError, ShapeError, TrainingError

from .conftest import CLASSES4, SMALL, quick_config

NO_VAL = np.zeros(0, dtype=np.int64)


def _overfit(optimizer: str, lr: float, updates: int) -> list[float]:
    d = synthetic_dataset(8, 40, width=21, n_classes=4, seed=0, onset_range=(2, 5))
    cfg = ModelConfig(encoder=(32,), hidden=32, classifier=(32,), predictor=(32,))
    r = fit(
        d.x,
        d.y,
        classes=CLASSES4,
        val_idx=NO_VAL,
        config=quick_config(epochs=updates, batch_size=8, chunk=40, lr=lr, optimizer=optimizer),
        model_config=cfg,
    )
    return [h["train_acc"] for h in r.history]


def test_one_tiny_batch_overfits_in_a_few_dozen_steps():
    acc = _overfit("adam", 1e-2, 60)
    assert acc[0] < 0.5 and max(acc[-5:]) >= 0.95


def test_adaterm_overfits_the_tiny_batch_after_its_warm_up():
    acc = _overfit("adaterm", 1e-2, 300)
    assert max(acc[-10:]) >= 0.95


def test_state_is_carried_between_chunks_and_zero_at_trajectory_starts():
    torch.manual_seed(0)
    model = ContactLSTM(
        ModelConfig(
            input_dim=5, n_classes=3, encoder=(6,), hidden=4, classifier=(4,), predictor=(4,)
        )
    )
    seen = []

    def hook(_module, args, output):
        hx = args[1] if len(args) > 1 else None
        seen.append(
            (
                None if hx is None else hx[0].clone(),
                hx is not None and hx[0].requires_grad,
                output[1][0].detach().clone(),
            )
        )

    model.lstm.register_forward_hook(hook)
    opt = torch.optim.SGD(model.parameters(), lr=0.0)  # lr 0: weights stay, so states compare
    x = torch.rand(2, 25, 5)
    kw = dict(chunk=10, gamma=0.02, precision="fp32")
    train_batch(model, opt, x, torch.tensor([0, 2]), torch.tensor([25, 25]), **kw)
    train_batch(model, opt, x, torch.tensor([0, 2]), torch.tensor([25, 25]), **kw)
    assert len(seen) == 6  # 3 chunks (10, 10, 5) per batch
    assert seen[0][0] is None and seen[3][0] is None  # each batch starts from zero
    for prev, cur in ((0, 1), (1, 2), (3, 4), (4, 5)):
        torch.testing.assert_close(seen[cur][0], seen[prev][2])  # carried, values kept
        assert not seen[cur][1]  # detached
    with torch.no_grad():
        full = model.lstm(model.encoder(model.normalize(x)))[1][0]
    torch.testing.assert_close(seen[2][2], full)  # chunked == one pass over 25 steps


def test_training_is_deterministic_for_a_seed(tiny):
    kw = dict(classes=CLASSES4, config=quick_config(epochs=2), model_config=SMALL)
    a = fit(tiny.x, tiny.y, **kw)
    b = fit(tiny.x, tiny.y, **kw)
    assert a.history[-1]["loss"] == b.history[-1]["loss"]
    for pa, pb in zip(a.model.parameters(), b.model.parameters(), strict=True):
        assert torch.equal(pa, pb)
    np.testing.assert_array_equal(a.val_idx, b.val_idx)


def test_split_is_stratified_80_20_by_trajectory(tiny):
    r = fit(tiny.x, tiny.y, classes=CLASSES4, config=quick_config(epochs=1), model_config=SMALL)
    assert r.val_idx.size == 4 and r.train_idx.size == 20
    assert sorted(tiny.y[r.val_idx].tolist()) == [0, 1, 2, 3]


def test_resuming_continues_to_the_same_weights_as_an_uninterrupted_run(tmp_path, tiny):
    kw = dict(classes=CLASSES4, model_config=SMALL)
    straight = fit(tiny.x, tiny.y, config=quick_config(epochs=4), **kw)
    fit(tiny.x, tiny.y, config=quick_config(epochs=2), out_dir=tmp_path / "m", **kw)
    resumed = fit(
        tiny.x, tiny.y, config=quick_config(epochs=4), out_dir=tmp_path / "m", resume=True, **kw
    )
    assert [h["epoch"] for h in resumed.history] == [1, 2, 3, 4]
    for pa, pb in zip(straight.model.parameters(), resumed.model.parameters(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=0, atol=1e-6)
    assert (tmp_path / "m" / "learning_curve.png").stat().st_size > 1000
    assert (tmp_path / "m" / "history.json").is_file()


def test_warm_start_keeps_the_weights_and_rejects_other_classes(trained, tiny):
    model_dir, result = trained
    r = fit(
        tiny.x,
        tiny.y,
        classes=CLASSES4,
        config=quick_config(epochs=1, lr=1e-9),
        model_config=SMALL,
        init=model_dir,
    )
    for pa, pb in zip(result.model.parameters(), r.model.parameters(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(r.info.mean, result.info.mean)
    with pytest.raises(ModelError, match="classes"):
        fit(
            tiny.x,
            tiny.y,
            classes=("push", "pull", "no-touch", "grab-left"),
            config=quick_config(epochs=1),
            model_config=SMALL,
            init=model_dir,
        )


def test_frozen_parts_keep_the_warm_start_s_weights_and_the_rest_trains(trained, tiny):
    model_dir, result = trained
    r = fit(
        tiny.x,
        tiny.y,
        classes=CLASSES4,
        config=quick_config(epochs=2, freeze=("encoder", "encoder")),
        model_config=SMALL,
        init=model_dir,
    )
    base, new = dict(result.model.named_parameters()), dict(r.model.named_parameters())
    moved = {k for k in base if not torch.equal(base[k], new[k])}
    assert moved and all(not k.startswith("encoder.") for k in moved)
    assert {k.split(".")[0] for k in moved} >= {"lstm", "classifier"}
    assert quick_config(freeze=("lstm", "lstm")).freeze == ("lstm",)  # deduplicated
    with pytest.raises(ConfigError, match="freeze takes parts of encoder, lstm, got 'head'"):
        quick_config(freeze=("head",))


def test_callback_sees_every_epoch_and_the_cancel_flag_stops_training(tiny):
    stop = threading.Event()
    reports = []

    def on_epoch(rep):
        reports.append(rep)
        stop.set()

    r = fit(
        tiny.x,
        tiny.y,
        classes=CLASSES4,
        config=quick_config(epochs=5),
        model_config=SMALL,
        callback=on_epoch,
        cancel=stop,
    )
    assert r.cancelled and len(r.history) == 1 and reports[0].epoch == 1
    assert 0.0 <= reports[0].val_acc <= 1.0


def test_modality_exclusion_trains_on_the_remaining_columns(tiny):
    from smi_console.skin.frame import columns_for

    cols = columns_for(exclude=["acceleration"])
    r = fit(
        tiny.x,
        tiny.y,
        classes=CLASSES4,
        columns=cols,
        config=quick_config(epochs=1),
        model_config=SMALL,
    )
    assert r.model.config.input_dim == 172
    assert r.info.modalities == ("force", "proximity")


def test_lengths_mask_the_padding_out_of_the_loss(tiny):
    lengths = np.full(tiny.y.size, 40)
    lengths[::2] = 25
    x = tiny.x.copy()
    x[::2, 25:] = 1.0  # padding values must not matter
    kw = dict(classes=CLASSES4, config=quick_config(epochs=1), model_config=SMALL)
    a = fit(x, tiny.y, lengths=lengths, **kw)
    x[::2, 25:] = 0.0
    b = fit(x, tiny.y, lengths=lengths, **kw)
    assert a.history[0]["loss"] == pytest.approx(b.history[0]["loss"], rel=1e-6)


def test_bad_training_input_gives_clear_errors(tiny):
    kw = dict(classes=CLASSES4, config=quick_config(epochs=1), model_config=SMALL)
    with pytest.raises(TrainingError, match="empty"):
        fit(np.zeros((0, 40, 301), np.float32), np.zeros(0, np.int64), **kw)
    x = tiny.x.copy()
    x[3, 5, 7] = np.nan
    with pytest.raises(InvalidFrameError, match="NaN"):
        fit(x, tiny.y, **kw)
    with pytest.raises(TrainingError, match=r"\[0, 4\)"):
        fit(tiny.x, tiny.y + 3, **kw)
    with pytest.raises(ShapeError, match="trajectories, steps, width"):
        fit(tiny.x[0], tiny.y, **kw)
    with pytest.raises(InvalidFrameError, match="prefix"):
        mask = np.ones(tiny.x.shape[:2], bool)
        mask[0, 3] = False
        fit(tiny.x, tiny.y, mask=mask, **kw)


def test_train_config_rejects_unknown_precision():
    from smi_console.errors import ConfigError

    with pytest.raises(ConfigError, match="auto, fp32 or bf16"):
        TrainConfig(precision="fp16")


def test_validate_every_skips_validation_but_not_the_last_epoch_and_not_the_weights(tiny):
    kw = dict(classes=CLASSES4, model_config=SMALL)
    every = fit(tiny.x, tiny.y, config=quick_config(epochs=5), **kw)
    sparse = fit(tiny.x, tiny.y, config=quick_config(epochs=5, validate_every=2), **kw)
    val = [h["val_acc"] for h in sparse.history]
    assert [v is None for v in val] == [True, False, True, False, False]  # 2, 4 and the last
    for a, b in zip(every.history, sparse.history, strict=True):
        assert a["loss"] == b["loss"]  # validation never changes the training
        if b["val_acc"] is not None:
            assert b["val_acc"] == a["val_acc"]
        else:
            assert b["eval_seconds"] < 1e-3
    from smi_console.errors import ConfigError

    with pytest.raises(ConfigError, match="validate_every must be >= 1"):
        TrainConfig(validate_every=0)
