"""``fit``: the Python API that trains a classifier on any ``(N, T, D)`` array."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from smi_console.classes import CLASS_SLUGS
from smi_console.classifier.augment import DeviceJitter
from smi_console.classifier.checkpoint import (
    ModelInfo,
    load_model,
)
from smi_console.classifier.model import ContactLSTM, ModelConfig
from smi_console.classifier.run_record import RunWriter, json_safe
from smi_console.classifier.sequences import (
    Sequences,
    make_sequences,
    normalization_stats,
    stratified_split,
)
from smi_console.classifier.train import (
    Callback,
    Cancel,
    RunState,
    TrainConfig,
    check_trainable,
    make_optimizer,
    resolve_device,
    resolve_precision,
    run_epoch,
)
from smi_console.errors import ConfigError, ModelError, ShapeError, TrainingError
from smi_console.skin.frame import FRAME_WIDTH, MODALITIES, modality_columns


@dataclass(frozen=True)
class TrainResult:
    """The outcome of :func:`fit`.

    Attributes:
        model: the trained model (on the CPU, eval mode).
        info: its description, as saved in ``model.json``.
        history: one dict per epoch (see :class:`EpochReport`).
        train_idx: indices of the training trajectories.
        val_idx: indices of the validation trajectories.
        cancelled: the run stopped early on the cancel flag.
        out_dir: the model directory, if one was written.
        precision: the precision actually used (``fp32`` or ``bf16``).
        device: the device used.
        seconds: wall time of the whole run.
    """

    model: ContactLSTM
    info: ModelInfo
    history: list[dict[str, Any]]
    train_idx: np.ndarray
    val_idx: np.ndarray
    cancelled: bool
    out_dir: Path | None
    precision: str
    device: str
    seconds: float


def modalities_of(columns: np.ndarray, width: int) -> tuple[str, ...]:
    """The modalities fully covered by ``columns`` of a 301-wide frame (``()`` otherwise)."""
    if width != FRAME_WIDTH:
        return ()
    cols = set(int(c) for c in columns)
    return tuple(m for m in MODALITIES if set(modality_columns(m).tolist()) <= cols)


@dataclass(frozen=True)
class _Plan:
    """The validated inputs of one run."""

    seqs: Sequences
    cols: np.ndarray
    width: int
    train_idx: np.ndarray
    val_idx: np.ndarray
    mcfg: ModelConfig


def _plan(
    x: np.ndarray,
    y: np.ndarray,
    *,
    classes: tuple[str, ...],
    lengths: np.ndarray | None,
    mask: np.ndarray | None,
    columns: np.ndarray | None,
    val_idx: np.ndarray | None,
    config: TrainConfig,
    model_config: ModelConfig | None,
) -> _Plan:
    x = np.asarray(x)
    if x.ndim != 3:
        raise ShapeError(f"frames must be (trajectories, steps, width), got shape {x.shape}")
    width = x.shape[2]
    cols = np.arange(width) if columns is None else np.asarray(columns, dtype=np.int64)
    if cols.size == 0 or cols.min() < 0 or cols.max() >= width:
        raise ShapeError(f"columns must index the {width} frame columns, got {cols[:5]}...")
    xs = x if np.array_equal(cols, np.arange(width)) else x[..., cols]
    seqs = make_sequences(xs, y, n_classes=len(classes), lengths=lengths, mask=mask)
    if val_idx is None:
        train_idx, val_idx = stratified_split(seqs.y, config.val_fraction, config.seed)
    else:
        val_idx = np.sort(np.asarray(val_idx, dtype=np.int64))
        train_idx = np.setdiff1d(np.arange(seqs.n), val_idx)
    check_trainable(seqs.subset(train_idx), len(classes))
    mcfg = dataclasses.replace(
        model_config or ModelConfig(), input_dim=int(cols.size), n_classes=len(classes)
    )
    return _Plan(seqs, cols, width, train_idx, val_idx, mcfg)


def _new_model(
    plan: _Plan,
    train: Sequences,
    classes: tuple[str, ...],
    *,
    config: TrainConfig,
    init: str | Path | None,
    data_hash: str | None,
) -> tuple[ContactLSTM, ModelInfo]:
    torch.manual_seed(config.seed)
    model = ContactLSTM(plan.mcfg)
    if init is not None:
        src, src_info = load_model(init)
        _check_compatible(src_info, plan.mcfg, classes, plan.cols, str(init))
        model.load_state_dict(src.state_dict())
        mean, std = src_info.mean, src_info.std
    else:
        mean, std = normalization_stats(train, config.std_floor)
    model.set_normalization(torch.from_numpy(mean), torch.from_numpy(std))
    info = ModelInfo(
        config=plan.mcfg,
        classes=classes,
        columns=tuple(int(c) for c in plan.cols),
        modalities=modalities_of(plan.cols, plan.width),
        mean=mean,
        std=std,
        frame_width=plan.width,
        data_hash=data_hash,
    )
    return model, info


def _resumed_model(
    out: Path | None, plan: _Plan, classes: tuple[str, ...], data_hash: str | None
) -> tuple[ContactLSTM, ModelInfo]:
    if out is None:
        raise ModelError("resume needs the model directory (out_dir) of the run")
    model, info = load_model(out)
    _check_compatible(info, plan.mcfg, classes, plan.cols, str(out))
    if data_hash is not None and info.data_hash not in (None, data_hash):
        raise ModelError(
            f"cannot resume {out}: it was trained on data {info.data_hash}, "
            f"this data is {data_hash}; train anew or warm start with --init"
        )
    return model, info


def fit(
    x: np.ndarray,
    y: np.ndarray,
    *,
    classes: Sequence[str] = CLASS_SLUGS,
    lengths: np.ndarray | None = None,
    mask: np.ndarray | None = None,
    columns: np.ndarray | None = None,
    val_idx: np.ndarray | None = None,
    config: TrainConfig = TrainConfig(),
    model_config: ModelConfig | None = None,
    out_dir: str | Path | None = None,
    init: str | Path | None = None,
    resume: bool = False,
    callback: Callback | None = None,
    cancel: Cancel | None = None,
    data_hash: str | None = None,
    epoch_rows: Callable[[int], np.ndarray] | None = None,
) -> TrainResult:
    """Train the contact-motion classifier.

    Args:
        x: ``(N, T, W)`` frames in [0, 1] (W = 301 for skin frames).
        y: ``(N,)`` index into ``classes`` of each trajectory's label.
        classes: class slugs, in output order.
        lengths: valid steps per trajectory (default all ``T``); or give ``mask``.
        mask: ``(N, T)`` prefix mask of valid steps.
        columns: columns of ``x`` the model sees (modality ablations); default all.
        val_idx: validation trajectories; default a stratified seeded split.
        config: training settings.
        model_config: layer sizes; ``input_dim``/``n_classes`` follow the data.
        out_dir: model directory to write (checkpoint every epoch, history, curve).
        init: warm start from this model directory (same layout, classes and columns;
            its normalisation is kept).
        resume: continue the run saved in ``out_dir``.
        callback: called with an :class:`EpochReport` after every epoch.
        cancel: a ``threading.Event`` or callable; checked before every batch.
        data_hash: recorded in the checkpoint; a resumed run must match it.
        epoch_rows: given the epoch (1-based), the rows of ``x`` it trains on, a subset of
            the training rows (a quick update's replay drawn afresh each epoch); default
            every training row.

    Raises:
        TrainingError: empty data or labels out of range.
        ShapeError, InvalidFrameError: malformed arrays.
        ModelError: ``init``/``resume`` checkpoints that do not fit the data.
    """
    t_start = time.perf_counter()
    if config.threads:
        torch.set_num_threads(config.threads)
    classes = tuple(classes)
    plan = _plan(
        x,
        y,
        classes=classes,
        lengths=lengths,
        mask=mask,
        columns=columns,
        val_idx=val_idx,
        config=config,
        model_config=model_config,
    )
    train, val = plan.seqs.subset(plan.train_idx), plan.seqs.subset(plan.val_idx)
    out = Path(out_dir) if out_dir is not None else None
    device = resolve_device(config.device)
    precision = resolve_precision(config.precision, device)
    if resume:
        model, info = _resumed_model(out, plan, classes, data_hash)
    else:
        model, info = _new_model(
            plan, train, classes, config=config, init=init, data_hash=data_hash
        )
    model.to(device)
    optimizer = make_optimizer(model, config)
    saver = RunWriter(out, config, precision, plan.train_idx, plan.val_idx)
    jitter = None
    if config.augment == "device":
        if plan.width != FRAME_WIDTH:
            raise ConfigError(
                f"augment=device reads skin frames ({FRAME_WIDTH} columns), got {plan.width}"
            )
        jitter = DeviceJitter.for_columns(plan.cols)
    run = saver.restore(optimizer) if resume else RunState()

    for epoch in range(run.epoch + 1, config.epochs + 1):
        validate = epoch % config.validate_every == 0 or epoch == config.epochs
        rows = None if epoch_rows is None else _positions(plan.train_idx, epoch_rows(epoch))
        report = run_epoch(
            model,
            optimizer,
            train,
            val if validate else None,
            epoch=epoch,
            config=config,
            device=device,
            precision=precision,
            cancel=cancel,
            jitter=jitter,
            rows=rows,
        )
        if report is None:
            run.cancelled = True
            break
        run.epoch = epoch
        run.history.append(json_safe(dataclasses.asdict(report)))
        info = saver.save(model, info, optimizer, run)
        if callback is not None:
            callback(report)
    model.cpu().eval()
    info = saver.save(model, info, optimizer, run, final=True)
    return TrainResult(
        model=model,
        info=info,
        history=run.history,
        train_idx=plan.train_idx,
        val_idx=plan.val_idx,
        cancelled=run.cancelled,
        out_dir=out,
        precision=precision,
        device=str(device),
        seconds=time.perf_counter() - t_start,
    )


def _positions(train_idx: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Positions in the training part of the data rows ``rows``; :class:`TrainingError` if
    one is not a training row."""
    rows = np.asarray(rows, dtype=np.int64)
    pos = np.searchsorted(train_idx, rows)
    ok = (pos < train_idx.size) & (train_idx[np.minimum(pos, train_idx.size - 1)] == rows)
    if rows.size == 0 or not ok.all():
        raise TrainingError(
            "an epoch's rows must be a non-empty subset of the training rows, got "
            f"{rows[~ok][:5].tolist() if rows.size else 'none'}"
        )
    return pos


def _check_compatible(
    info: ModelInfo, mcfg: ModelConfig, classes: tuple[str, ...], cols: np.ndarray, where: str
) -> None:
    if info.config != mcfg:
        raise ModelError(
            f"{where}: its layout {info.config.to_dict()} differs from the requested "
            f"{mcfg.to_dict()}"
        )
    if info.classes != classes:
        raise ModelError(f"{where}: trained on classes {list(info.classes)}, not {list(classes)}")
    if list(info.columns) != cols.tolist():
        raise ModelError(
            f"{where}: trained on modalities {list(info.modalities)} "
            f"({len(info.columns)} columns), not the {cols.size} columns requested"
        )


def load_sequences_for(info: ModelInfo, x: np.ndarray, y: np.ndarray, **kw: Any) -> Sequences:
    """Select ``info``'s columns of raw frames ``x`` and validate them for evaluation."""
    x = np.asarray(x)
    if x.ndim != 3 or x.shape[2] != info.frame_width:
        raise ShapeError(f"the model reads frames of width {info.frame_width}, got shape {x.shape}")
    xs = x[..., np.asarray(info.columns)] if len(info.columns) != x.shape[2] else x
    return make_sequences(xs, y, n_classes=len(info.classes), **kw)
