"""What a training run writes as it goes: metrics, history, checkpoints for resuming."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from smi_console.classifier.checkpoint import ModelInfo, read_info, save_model, write_json
from smi_console.classifier.model import ContactLSTM
from smi_console.classifier.plots import learning_curve_png
from smi_console.classifier.resume import load_train_state, save_train_state
from smi_console.classifier.train import RunState, TrainConfig
from smi_console.errors import ModelError


def json_safe(d: dict[str, Any]) -> dict[str, Any]:
    """NaN (no validation data) becomes ``None``: strict JSON readers reject NaN."""
    return {k: None if isinstance(v, float) and np.isnan(v) else v for k, v in d.items()}


def run_metrics(run: RunState) -> dict[str, Any]:
    """The ``metrics`` block of ``model.json`` from the history so far."""
    if not run.history:
        return {"epochs": 0, "cancelled": run.cancelled}
    val = [np.nan if h["val_acc"] is None else h["val_acc"] for h in run.history]
    best = int(np.nanargmax(val)) if not np.all(np.isnan(val)) else len(val) - 1
    return {
        "epochs": run.epoch,
        "val_acc": run.history[-1]["val_acc"],
        "train_acc": run.history[-1]["train_acc"],
        "best_val_acc": run.history[best]["val_acc"],
        "best_epoch": run.history[best]["epoch"],
        "train_seconds": float(sum(h["seconds"] + h["eval_seconds"] for h in run.history)),
        "cancelled": run.cancelled,
        **_time_to(run.history, 0.95),
    }


def _time_to(history: list[dict[str, Any]], level: float) -> dict[str, Any]:
    """Epoch and cumulative seconds (updates + validation) when val ACC first reaches ``level``."""
    elapsed = 0.0
    for h in history:
        elapsed += h["seconds"] + h["eval_seconds"]
        if h["val_acc"] is not None and h["val_acc"] >= level:
            return {"epoch_to_val_acc_95": h["epoch"], "seconds_to_val_acc_95": elapsed}
    return {"epoch_to_val_acc_95": None, "seconds_to_val_acc_95": None}


@dataclass(frozen=True)
class RunWriter:
    """Writes the model directory after every epoch (nothing if ``out`` is None).

    Attributes:
        out: the model directory, or ``None`` for an in-memory run.
        config: the run's settings (recorded in ``model.json``).
        precision: the precision actually used.
        train_idx: rows of the training trajectories.
        val_idx: rows of the validation trajectories (checked on resume).
    """

    out: Path | None
    config: TrainConfig
    precision: str
    train_idx: np.ndarray
    val_idx: np.ndarray

    def _train_doc(self) -> dict[str, Any]:
        return {
            **self.config.to_dict(),
            "precision_used": self.precision,
            "n_train": int(self.train_idx.size),
            "n_val": int(self.val_idx.size),
        }

    def save(
        self,
        model: ContactLSTM,
        info: ModelInfo,
        optimizer: torch.optim.Optimizer,
        run: RunState,
        *,
        final: bool = False,
    ) -> ModelInfo:
        info = replace(info, metrics=run_metrics(run), train=self._train_doc())
        if self.out is None:
            return info
        save_model(self.out, model, info)
        progress = {"epoch": run.epoch, "history": run.history, "val_idx": self.val_idx.tolist()}
        save_train_state(self.out, optimizer, progress)
        write_json(self.out / "history.json", run.history)
        if final and run.history:
            learning_curve_png(run.history, self.out / "learning_curve.png")
        return read_info(self.out)

    def restore(self, optimizer: torch.optim.Optimizer) -> RunState:
        assert self.out is not None
        progress = load_train_state(self.out, optimizer)
        saved_val = progress.get("val_idx")
        if saved_val is not None and saved_val != self.val_idx.tolist():
            raise ModelError(
                f"cannot resume {self.out}: the validation split differs from the saved one"
            )
        return RunState(epoch=int(progress["epoch"]), history=list(progress["history"]))
