"""One training pipeline: a store in, a trained and evaluated model out.

`smi-console train`, the console's retrain and the experiments all call
:func:`train_model` with a :class:`TrainRequest`, so a model's validation numbers mean the
same wherever it was trained: the same stored split (:func:`smi_console.data.split.
stratified_split` over the store's ids, seeded by ``config.seed``), the same
:func:`~smi_console.classifier.trainer.fit`, the same metrics beside the data's ceiling.
A warm start from a model with a record of what it knew (``trained.json``) keeps that
model's roles: what it trained on stays training data, what it validated on stays
validation data, and new trajectories take their role from their content
(:func:`~.store_io.content_role`); the base
model is evaluated beside the new one on the same validation trajectories.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.classifier.compare import Comparison, compare
from smi_console.classifier.evaluate import Metrics
from smi_console.classifier.model import ModelConfig
from smi_console.classifier.replay import ReplayPlan, plan_replay
from smi_console.classifier.train import Callback, Cancel, TrainConfig
from smi_console.classifier.trainer import TrainResult, fit
from smi_console.data.records import TrajectoryRecord
from smi_console.data.trained import Trained, load_trained, signal_key, write_trained
from smi_console.errors import TrainingError, UnknownNameError
from smi_console.skin.frame import Modality, Side

if TYPE_CHECKING:
    from smi_console.classifier.checkpoint import ModelInfo
    from smi_console.classifier.model import ContactLSTM
    from smi_console.classifier.sequences import Sequences
    from smi_console.classifier.store_io import SplitArrays


@dataclass(frozen=True)
class TrainRequest:
    """What to train.

    Attributes:
        data: the dataset store (opened read-only).
        config: training settings (the split's seed and fraction are ``config.seed`` and
            ``config.val_fraction``).
        out: the model directory to write (``None``: keep the model in memory only).
        classes: the classes to train on, in output order.
        exclude: modalities the model does not see (ablations).
        model: layer sizes of a fresh model (``None``: the paper's).
        init: warm start from this model directory.
        resume: continue the run saved in ``out``.
        val_operator: validate on this operator's trajectories and train on the others
            (leave one operator out) instead of the stored stratified split.
        train_sides: train only on these patches' trajectories (``None``: both); the
            validation trajectories stay those of both patches, so a model trained on one
            patch can be read against one trained on both (trick 1).
        replay: with ``init``, a quick update (:mod:`~smi_console.classifier.replay`):
            train on the training trajectories ``init`` did not know plus this many it
            knew, drawn per class; ``None``: on every training trajectory. A base model
            without a record of what it knew (``trained.json``) trains on every one.
        replay_each_epoch: with ``replay``, every epoch trains on the new trajectories
            and a fresh draw of ``replay`` known ones (all known ones are loaded), instead
            of one draw for the whole update.
    """

    data: Path
    config: TrainConfig = field(default_factory=TrainConfig)
    out: Path | None = None
    classes: tuple[str, ...] = CLASS_SLUGS
    exclude: tuple[Modality, ...] = ()
    model: ModelConfig | None = None
    init: Path | None = None
    resume: bool = False
    val_operator: str | None = None
    train_sides: tuple[Side, ...] | None = None
    replay: int | None = None
    replay_each_epoch: bool = False


@dataclass(frozen=True)
class TrainOutcome:
    """What :func:`train_model` produced.

    Attributes:
        result: the trained model, its history and the rows it trained and validated on.
        metrics: validation metrics (``None`` without validation trajectories).
        val_ids: store ids of the validation trajectories.
        data_hash: the store's content hash of the trajectories used.
        replay: a quick update's plan (``None``: every training trajectory was used).
        comparison: a warm start's base model beside the new one on the same validation
            trajectories, and the verdict (:mod:`~smi_console.classifier.compare`;
            ``None`` without ``init``).
    """

    result: TrainResult
    metrics: Metrics | None
    val_ids: tuple[int, ...]
    data_hash: str
    replay: ReplayPlan | None = None
    comparison: Comparison | None = None


def train_model(
    request: TrainRequest, *, callback: Callback | None = None, cancel: Cancel | None = None
) -> TrainOutcome:
    """Train on the request's store and evaluate on its validation trajectories.

    With ``request.out`` the model directory also gets the evaluation files
    (``confusion{,_last}.{json,png}``, ``metrics.json``), the metrics in ``model.json``
    and the validation ids.

    Raises:
        TrainingError: fewer than 2 trajectories of the classes.
        UnknownNameError: ``val_operator`` has no trajectories in the store.
    """
    from smi_console.classifier.checkpoint import update_metrics
    from smi_console.classifier.store_io import load_split, write_evaluation
    from smi_console.data.store import Store
    from smi_console.skin.frame import columns_for

    cfg = request.config
    base = load_trained(request.init) if request.init is not None else None
    plans: list[ReplayPlan] = []
    select = _replay_selector(request, base, plans)
    with Store.open(request.data, readonly=True) as store:
        data = load_split(
            store,
            request.classes,
            seed=cfg.seed,
            val_fraction=cfg.val_fraction,
            select_train=select,
            roles=None if base is None else (base.train, base.val),
        )
    if len(data.y) < 2:
        raise TrainingError(
            f"need at least 2 trajectories to train, the store {request.data} has {len(data.y)}"
        )
    if request.train_sides is not None:
        keep = data.val_mask() | np.isin(data.sides, request.train_sides)
        data = data.subset(np.flatnonzero(keep))
        if len(data.y) - len(data.val_idx) < 1:
            raise TrainingError(
                f"the store {request.data} has no training trajectories of the patch(es) "
                f"{', '.join(request.train_sides)}"
            )
    val_idx = data.val_idx
    if request.val_operator is not None:
        operators = np.array(data.operators)
        val_idx = np.flatnonzero(operators == request.val_operator)
        if val_idx.size == 0:
            raise UnknownNameError(
                "operator in the dataset", request.val_operator, sorted(set(operators.tolist()))
            )
    plan = plans[-1] if plans else None
    result = fit(
        data.x,
        data.y,
        classes=request.classes,
        columns=columns_for(exclude=request.exclude),
        val_idx=val_idx,
        config=cfg,
        model_config=_layout(request),
        out_dir=request.out,
        init=request.init,
        resume=request.resume,
        data_hash=data.data_hash,
        callback=callback,
        cancel=cancel,
        epoch_rows=None if plan is None else _epoch_rows(plan, data, val_idx, cfg.seed),
    )
    val = result.val_idx
    metrics = comparison = None
    if val.size and not result.cancelled:
        seqs, pred = _predict(result.model, result.info, data, val)
        metrics = _metrics(pred, seqs, data, val, request.classes)
        if request.init is not None:  # the base model on the same trajectories, beside it
            comparison = _compare(request, base, data, val, new=(seqs, pred, metrics))
    val_ids = tuple(int(data.ids[i]) for i in val)
    if request.out is not None and not result.cancelled:
        _write_trained(request.out, base, data, val)
        extra: dict[str, object] = {"validation_ids": list(val_ids)}
        if plan is not None:
            extra["replay"] = plan.counts()
        if request.train_sides is not None:
            extra["train_sides"] = list(request.train_sides)
        if metrics is not None:
            write_evaluation(request.out, metrics)
            extra["validation"] = metrics.to_dict()
        update_metrics(request.out, extra)
    return TrainOutcome(result, metrics, val_ids, data.data_hash, plan, comparison)


def _replay_selector(
    request: TrainRequest, base: Trained | None, plans: list[ReplayPlan]
) -> Callable[[list[TrajectoryRecord]], tuple[int, ...]] | None:
    """A quick update's choice of training trajectories (its plan appended to ``plans``),
    or ``None``: every one (no replay asked for, or a base model without a record)."""
    if request.replay is None or base is None:
        return None
    known = base.known
    replay, seed = int(request.replay), request.config.seed

    def select(records: list[TrajectoryRecord]) -> tuple[int, ...]:
        plans.append(
            plan_replay(records, known, replay, seed=seed, each_epoch=request.replay_each_epoch)
        )
        return plans[-1].ids

    return select


def _epoch_rows(
    plan: ReplayPlan, data: SplitArrays, val_idx: np.ndarray, seed: int
) -> Callable[[int], np.ndarray] | None:
    """For a replay drawn each epoch: the rows of ``data`` each epoch trains on (every new
    training row and a fresh stratified draw of the known ones); else ``None``."""
    if plan.each_epoch is None:
        return None
    from smi_console.classifier.replay import epoch_draw

    train_rows = np.setdiff1d(np.arange(len(data.y)), val_idx)
    pool = set(plan.replayed)
    known = np.array([r for r in train_rows if int(data.ids[r]) in pool], dtype=np.int64)
    new = np.setdiff1d(train_rows, known)
    labels = [str(data.y[r]) for r in known]
    n = plan.each_epoch

    def rows(epoch: int) -> np.ndarray:
        return np.union1d(new, known[epoch_draw(labels, n, seed=seed, epoch=epoch)])

    return rows


def _write_trained(out: Path, base: Trained | None, data: SplitArrays, val: np.ndarray) -> None:
    """Record what the new model knows: its training and validation trajectories, and for a
    warm start everything its base model knew, in the roles it knew them."""
    is_val = np.zeros(len(data.y), bool)
    is_val[val] = True
    train = {signal_key(k) for k, v in zip(data.signals, is_val, strict=True) if not v}
    validated = {signal_key(k) for k, v in zip(data.signals, is_val, strict=True) if v}
    origin = None
    if base is not None:  # the base's roles, also of trajectories not in this store
        train |= base.train
        validated |= base.val - train
        origin = base.origin
    write_trained(out, train, validated, origin)


def _predict(
    model: ContactLSTM, info: ModelInfo, data: SplitArrays, rows: np.ndarray
) -> tuple[Sequences, np.ndarray]:
    """``model``'s input (its own columns of the frames) on ``rows`` of ``data`` and the
    class it predicts at every step."""
    from smi_console.classifier.evaluate import predict
    from smi_console.classifier.trainer import load_sequences_for

    seqs = load_sequences_for(info, data.x[rows], data.y[rows])
    return seqs, predict(model, seqs)


def _metrics(
    pred: np.ndarray,
    seqs: Sequences,
    data: SplitArrays,
    rows: np.ndarray,
    classes: tuple[str, ...],
) -> Metrics:
    """The metrics of predictions ``pred`` on ``rows`` of ``data`` (``seqs``: their input)."""
    from smi_console.classifier.evaluate import compute_metrics

    return compute_metrics(
        pred,
        seqs,
        classes,
        [data.action_steps[i] for i in rows],
        onsets=[data.onsets[i] for i in rows],
    )


def _layout(request: TrainRequest) -> ModelConfig | None:
    """The layout to train: the request's, else a warm start's base model's (its sizes),
    else ``None`` (the paper's)."""
    if request.model is not None or request.init is None:
        return request.model
    from smi_console.classifier.checkpoint import read_info

    return read_info(request.init).config


def _compare(
    request: TrainRequest,
    base: Trained | None,
    data: SplitArrays,
    val: np.ndarray,
    *,
    new: tuple[Sequences, np.ndarray, Metrics],
) -> Comparison:
    """The new model beside its base on the validation rows (known vs new since the base);
    one forward pass per model (the new model's is ``new``: its input, predictions and
    metrics on every row), the parts' metrics from its predictions. The base reads the
    same input: a warm start has its base's columns (``fit`` checks them)."""
    from smi_console.classifier.checkpoint import load_model
    from smi_console.classifier.evaluate import predict

    assert request.init is not None
    # new: recorded since the lineage's first model (no record: every row is known)
    known = None if base is None else base.origin
    is_new = np.array(
        [known is not None and signal_key(data.signals[i]) not in known for i in val],
        dtype=bool,
    )
    seqs, pred_new, metrics_new = new
    preds = {"new": pred_new, "base": predict(load_model(request.init)[0], seqs)}
    pos = {int(r): k for k, r in enumerate(val)}

    def evaluate(which: str, rows: np.ndarray) -> Metrics:
        if which == "new" and rows.size == val.size:
            return metrics_new
        at = np.array([pos[int(r)] for r in rows], dtype=np.int64)
        return _metrics(preds[which][at], seqs.subset(at), data, rows, request.classes)

    return compare(metrics_new, evaluate, val, is_new)
