"""The retrain job's body (runs in the training process started by :mod:`jobs`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the worker imports torch only inside the child process
    from smi_console.classifier.evaluate import Metrics


def train(
    data_dir: str,
    out_dir: str,
    options: dict[str, Any],
    *,
    report: Callable[[dict[str, Any]], None],
    cancelled: Callable[[], bool],
) -> dict[str, Any]:
    """Train on every live trajectory of the store in ``data_dir``; write the model to ``out_dir``.

    The same pipeline as ``smi-console train``
    (:func:`~smi_console.classifier.pipeline.train_model`): the same stored split and the
    same metrics, so the console's comparison reads like the command line's numbers.

    Args:
        data_dir: the dataset store (opened read-only).
        out_dir: the new model folder.
        options: ``epochs``, ``seed``, ``val_fraction``, ``base_model`` (warm start
            folder or ``None``), ``hidden`` (LSTM size of a fresh model), ``batch_size``, ``lr``,
            ``replay`` (with a base model: a quick update, ``TrainRequest.replay``),
            ``replay_each_epoch`` (``TrainRequest.replay_each_epoch``),
            ``validate_every`` (``TrainConfig.validate_every``).
        report: receives ``epoch``, ``epochs``, ``loss``, ``train_acc``, ``val_acc``.
        cancelled: true once the user cancelled.

    Returns:
        Validation metrics: ``acc`` (eq. 11) beside ``ceiling`` (the share of steps at
        or after the action), ``acc_after_action`` and ``acc_last``; ``per_class`` (17
        values, class order), ``confusion``; for a warm start ``baseline``, the same of
        the base model on the same validation trajectories; for a quick update ``replay``.
    """
    from smi_console.classifier.compare import RULE
    from smi_console.classifier.model import ModelConfig
    from smi_console.classifier.pipeline import TrainRequest, train_model
    from smi_console.classifier.train import TrainConfig

    cfg = TrainConfig(
        epochs=int(options.get("epochs", 20)),
        batch_size=int(options.get("batch_size", 32)),
        val_fraction=float(options.get("val_fraction", 0.2)),
        seed=int(options.get("seed", 0)),
        lr=float(options.get("lr") or TrainConfig.lr),
        optimizer=options.get("optimizer") or TrainConfig.optimizer,
        threads=int(options["threads"]) if options.get("threads") else None,  # None: the job's
        progress=False,
        validate_every=int(options.get("validate_every") or 1),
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

    request = TrainRequest(
        data=Path(data_dir),
        config=cfg,
        out=Path(out_dir),
        model=model_cfg,
        init=Path(base) if base else None,
        replay=None if options.get("replay") is None else int(options["replay"]),
        replay_each_epoch=bool(options.get("replay_each_epoch", False)),
    )
    outcome = train_model(request, callback=on_epoch, cancel=cancelled)
    if outcome.result.cancelled:
        return {"cancelled": True}
    m = outcome.metrics
    if m is None:  # no validation trajectories: nothing to compare
        return {"acc": None, "n_val": 0, "epochs": len(outcome.result.history)}
    extra: dict[str, Any] = {}
    if outcome.replay is not None:
        extra["replay"] = outcome.replay.counts()
    c = outcome.comparison
    if c is not None:  # the base model on the same validation trajectories, and the verdict
        extra["baseline"] = {**_summary(c.base), "n_val": len(outcome.val_ids)}
        extra["comparison"] = {
            "better": c.better,
            "rule": RULE,
            **{
                part: {
                    "n_val": pair[0].n_trajectories,
                    "current": _summary(pair[0]),
                    "new": _summary(pair[1]),
                }
                for part, pair in (("known", c.known), ("fresh", c.fresh))
                if pair is not None
            },
        }
    return {
        **_summary(m),
        "n_val": len(outcome.val_ids),
        "epochs": len(outcome.result.history),
        "data_hash": outcome.data_hash,
        "seconds": float(outcome.result.seconds),
        **extra,
    }


def _summary(m: Metrics) -> dict[str, Any]:
    from smi_console.classes import CLASS_SLUGS

    return {
        "acc": float(m.acc),
        "ceiling": float(m.ceiling),
        "acc_after_action": float(m.acc_after_action),
        "acc_last": float(m.acc_last),
        "per_class": [m.per_class_acc.get(c) for c in CLASS_SLUGS],
        "confusion": m.confusion,
    }
