"""The retrain job's body (runs in the training process started by :mod:`jobs`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from smi_console.errors import TrainingError


def train(
    data_dir: str,
    out_dir: str,
    options: dict[str, Any],
    *,
    report: Callable[[dict[str, Any]], None],
    cancelled: Callable[[], bool],
) -> dict[str, Any]:
    """Train on every live trajectory of the store in ``data_dir``; write the model to ``out_dir``.

    Args:
        data_dir: the dataset store (opened read-only).
        out_dir: the new model folder.
        options: ``epochs``, ``seed``, ``val_fraction``, ``base_model`` (warm start
            folder or ``None``), ``hidden`` (LSTM size of a fresh model), ``batch_size``, ``lr``.
        report: receives ``epoch``, ``epochs``, ``loss``, ``train_acc``, ``val_acc``.
        cancelled: true once the user cancelled.

    Returns:
        Validation metrics: ``acc`` (eq. 11) beside ``ceiling`` (the share of steps at
        or after the action), ``acc_after_action`` and ``acc_last``; ``per_class`` (17
        values, class order), ``confusion``.
    """
    from smi_console.classes import CLASS_SLUGS
    from smi_console.classifier.evaluate import compute_metrics, predict
    from smi_console.classifier.model import ModelConfig
    from smi_console.classifier.sequences import make_sequences
    from smi_console.classifier.train import TrainConfig
    from smi_console.classifier.trainer import fit
    from smi_console.data.store import Store

    with Store.open(data_dir, readonly=True) as store:
        arrays = store.arrays()
        data_hash = store.data_hash()
    x, y = arrays.X, arrays.y
    if len(y) < 2:
        raise TrainingError(f"need at least 2 trajectories to retrain, the store has {len(y)}")
    cfg = TrainConfig(
        epochs=int(options.get("epochs", 20)),
        batch_size=int(options.get("batch_size", 32)),
        val_fraction=float(options.get("val_fraction", 0.2)),
        seed=int(options.get("seed", 0)),
        lr=float(options.get("lr") or TrainConfig.lr),
        optimizer=options.get("optimizer") or TrainConfig.optimizer,
        threads=int(options.get("threads", 1)),
        progress=False,
    )
    base = options.get("base_model")
    model_cfg = None
    if not base and options.get("hidden"):
        h = int(options["hidden"])
        model_cfg = ModelConfig(encoder=(h, h), hidden=h, classifier=(h,), predictor=(h,))

    def on_epoch(r: Any) -> None:
        report(
            {
                "epoch": int(r.epoch),
                "epochs": int(r.epochs),
                "loss": float(r.loss),
                "train_acc": float(r.train_acc),
                "val_acc": None if np.isnan(r.val_acc) else float(r.val_acc),
            }
        )

    result = fit(
        x,
        y,
        config=cfg,
        model_config=model_cfg,
        out_dir=Path(out_dir),
        init=base or None,
        callback=on_epoch,
        cancel=cancelled,
        data_hash=data_hash,
    )
    if result.cancelled:
        return {"cancelled": True}
    idx = result.val_idx if len(result.val_idx) else result.train_idx
    seqs = make_sequences(x[idx], y[idx], n_classes=len(CLASS_SLUGS))
    metas = [arrays.records[int(i)].meta for i in idx]
    actions = [m.action_step for m in metas]
    m = compute_metrics(
        predict(result.model, seqs),
        seqs,
        CLASS_SLUGS,
        actions,
        onsets=[m.onset_step for m in metas],
    )
    return {
        "acc": float(m.acc),
        "ceiling": float(m.ceiling),
        "acc_after_action": float(m.acc_after_action),
        "acc_last": float(m.acc_last),
        "per_class": [m.per_class_acc.get(c) for c in CLASS_SLUGS],
        "confusion": m.confusion,
        "n_val": int(len(result.val_idx)),
        "epochs": len(result.history),
        "data_hash": data_hash,
    }
