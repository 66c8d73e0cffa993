"""Training as in the paper: batches of whole trajectories, truncated BPTT, AdaTerm.

Each batch of 128 shuffled trajectories is fed from its start; every ``chunk`` (100)
steps, or at the end, the summed loss of eq. 6 so far is back-propagated and the
optimizer steps; the LSTM state is carried into the next chunk (detached) and starts
from zero only at trajectory starts. Each chunk is one ``nn.LSTM`` call.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, get_args

import numpy as np
import torch
from tqdm.auto import tqdm

from smi_console.classifier.adaterm import AdaTerm
from smi_console.classifier.augment import DeviceJitter
from smi_console.classifier.evaluate import Precision, autocast, predict, step_accuracy
from smi_console.classifier.loss import Reduction, chunk_loss
from smi_console.classifier.model import ContactLSTM, LSTMState
from smi_console.classifier.sequences import Sequences
from smi_console.errors import ConfigError, TrainingError

PrecisionOption = Literal["auto", "fp32", "bf16"]
DeviceOption = Literal["auto", "cpu", "cuda"]
OptimizerName = Literal["adaterm", "adam"]
AugmentOption = Literal["none", "device"]
FrozenPart = Literal["encoder", "lstm"]


@dataclass(frozen=True)
class TrainConfig:
    """Settings of one training run (defaults: the paper's)."""

    epochs: int = 200  # passes over the training trajectories
    batch_size: int = 128  # trajectories per batch
    chunk: int = 100  # truncated-BPTT length: an update every `chunk` steps
    lr: float = 5e-4  # optimizer step size
    gamma: float = 0.02  # weight of the next-frame predictor NLL (0 = off)
    optimizer: OptimizerName = "adaterm"  # "adam" only for baselines
    val_fraction: float = 0.2  # share of trajectories per class held out for validation
    seed: int = 0  # seeds the split, the initial weights and the batch order
    precision: PrecisionOption = "auto"  # auto: bf16 autocast on CPUs with bf16 units
    device: DeviceOption = "auto"  # auto: CUDA when present
    threads: int | None = None  # torch CPU threads (None: leave torch's setting)
    std_floor: float = 0.01  # lower bound of the per-column normalisation std
    progress: bool = True  # show a tqdm bar per epoch
    validate_every: int = 1  # validate after every n-th epoch and after the last (a quick
    #   update validates once, at the end: the comparison reads the final model anyway)
    # Options beside the paper's recipe (defaults: the paper's), each with an ablation in
    # docs/results/classifier.md:
    augment: AugmentOption = "none"  # device: each trajectory read through another
    #   device's gains and biases, within the firmware's spreads (classifier/augment.py)
    prediction: Reduction = "sum"  # ln p_p over the D columns: summed (a joint diagonal
    #   Gaussian) or averaged (gamma then weighs one column's NLL per step)
    freeze: tuple[FrozenPart, ...] = ()  # parts kept at their initial (a warm start's)
    #   weights: no gradient, no update (docs/results/iterative-loop.md measures it)

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "chunk", "validate_every"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.precision not in ("auto", "fp32", "bf16"):
            raise ConfigError(f"precision must be auto, fp32 or bf16, got {self.precision!r}")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ConfigError(f"device must be auto, cpu or cuda, got {self.device!r}")
        if self.optimizer not in ("adaterm", "adam"):
            raise ConfigError(f"optimizer must be adaterm or adam, got {self.optimizer!r}")
        for name, allowed in (
            ("augment", get_args(AugmentOption)),
            ("prediction", get_args(Reduction)),
        ):
            if getattr(self, name) not in allowed:
                raise ConfigError(
                    f"{name} must be one of {', '.join(allowed)}, got {getattr(self, name)!r}"
                )
        bad = [f for f in self.freeze if f not in get_args(FrozenPart)]
        if bad:
            raise ConfigError(
                f"freeze takes parts of {', '.join(get_args(FrozenPart))}, got {bad[0]!r}"
            )
        object.__setattr__(self, "freeze", tuple(dict.fromkeys(self.freeze)))
        if self.gamma < 0 or self.lr <= 0:
            raise ConfigError(f"need gamma >= 0 and lr > 0, got {self.gamma}, {self.lr}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return asdict(self)


@dataclass(frozen=True)
class EpochReport:
    """Progress after one epoch, passed to the callback and kept in the history.

    Attributes:
        epoch: 1-based epoch number.
        epochs: epochs planned in total.
        loss: mean summed loss of eq. 6 per trajectory over the epoch's chunks.
        classification: the classification part of ``loss``.
        prediction: the predictor NLL part (before ``γ``).
        train_acc: eq. 11 over the training steps seen this epoch (running, as trained).
        val_acc: eq. 11 on the validation trajectories after the epoch (NaN if none).
        seconds: wall time of the epoch's updates.
        eval_seconds: wall time of the validation pass.
    """

    epoch: int
    epochs: int
    loss: float
    classification: float
    prediction: float
    train_acc: float
    val_acc: float
    seconds: float
    eval_seconds: float


Callback = Callable[[EpochReport], None]
Cancel = threading.Event | Callable[[], bool]


@dataclass
class RunState:
    """What the loop carries between epochs (kept in the checkpoint for resuming)."""

    epoch: int = 0
    history: list[dict[str, Any]] = field(default_factory=list)
    cancelled: bool = False


def resolve_device(option: DeviceOption) -> torch.device:
    """``auto`` → CUDA when available, else CPU."""
    if option == "cuda" and not torch.cuda.is_available():
        raise ConfigError("device cuda requested but CUDA is not available; use cpu or auto")
    if option == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(option)


def cpu_has_bf16() -> bool:
    """True when the CPU has bf16 matrix instructions (AVX512-BF16 or AMX)."""
    try:
        return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())
    except AttributeError:  # pragma: no cover - older torch
        return False


def resolve_precision(option: PrecisionOption, device: torch.device) -> Precision:
    """``auto`` → bf16 autocast on CPUs with bf16 units, fp32 elsewhere (CUDA included)."""
    if option == "auto":
        return "bf16" if device.type == "cpu" and cpu_has_bf16() else "fp32"
    return option


def make_optimizer(model: ContactLSTM, config: TrainConfig) -> torch.optim.Optimizer:
    """AdaTerm with the paper's settings (or Adam for baselines) over the parameters that
    are not frozen (``config.freeze``: those get ``requires_grad=False``, so the backward
    pass skips their gradients)."""
    for part in config.freeze:
        getattr(model, part).requires_grad_(False)
    params = [p for p in model.parameters() if p.requires_grad]
    if config.optimizer == "adam":
        return torch.optim.Adam(params, lr=config.lr)
    return AdaTerm(params, lr=config.lr)


def _cancelled(cancel: Cancel | None) -> bool:
    if cancel is None:
        return False
    return cancel.is_set() if isinstance(cancel, threading.Event) else bool(cancel())


def _detach(state: LSTMState) -> LSTMState:
    return state[0].detach(), state[1].detach()


def train_batch(
    model: ContactLSTM,
    optimizer: torch.optim.Optimizer,
    x: torch.Tensor,
    y: torch.Tensor,
    lengths: torch.Tensor,
    *,
    chunk: int,
    gamma: float,
    precision: Precision,
    prediction: Reduction = "sum",
) -> dict[str, float]:
    """Truncated BPTT over one batch ``x`` ``(B, T, D)`` from the trajectories' start.

    Returns the batch's summed loss parts per trajectory, correct steps and valid steps.
    """
    b, steps, _ = x.shape
    device = x.device
    t_idx = torch.arange(steps, device=device)
    mask = t_idx[None, :] < lengths[:, None]
    next_mask = (t_idx[None, :] + 1) < lengths[:, None]
    state: LSTMState | None = None
    sums = {"loss": 0.0, "classification": 0.0, "prediction": 0.0, "correct": 0, "steps": 0}
    for start in range(0, steps, chunk):
        end = min(start + chunk, steps)
        with autocast(device, precision):
            out = model(x[:, start:end], state, predict=gamma > 0)
        nxt = None
        if gamma > 0:
            with torch.no_grad():
                nxt = model.normalize(x[:, start + 1 : end + 1])
                if nxt.shape[1] < end - start:  # the last step has no successor
                    pad = torch.zeros_like(nxt[:, :1]).expand(-1, end - start - nxt.shape[1], -1)
                    nxt = torch.cat([nxt, pad], dim=1)
        part = chunk_loss(
            out,
            y,
            mask[:, start:end],
            nxt,
            next_mask[:, start:end],
            gamma=gamma,
            reduction=prediction,
        )
        optimizer.zero_grad(set_to_none=True)
        part.total.backward()
        optimizer.step()
        state = _detach(out.state)
        sums["loss"] += part.classification + gamma * part.prediction
        sums["classification"] += part.classification
        sums["prediction"] += part.prediction
        sums["correct"] += part.correct
        sums["steps"] += part.steps
    return sums


def run_epoch(
    model: ContactLSTM,
    optimizer: torch.optim.Optimizer,
    train: Sequences,
    val: Sequences | None,
    *,
    epoch: int,
    config: TrainConfig,
    device: torch.device,
    precision: Precision,
    cancel: Cancel | None = None,
    jitter: DeviceJitter | None = None,
    rows: np.ndarray | None = None,
) -> EpochReport | None:
    """One pass over ``train`` (or its ``rows``) in a seeded shuffled order; ``None`` if
    cancelled.

    With ``jitter`` each batch's frames are read through other devices' gains and biases
    (drawn from the epoch's seeded generator after the order).
    """
    model.train()
    rng = np.random.default_rng([config.seed, epoch])
    order = rng.permutation(train.n if rows is None else np.asarray(rows, dtype=np.int64))
    n_seen = len(order)
    batches = [order[i : i + config.batch_size] for i in range(0, n_seen, config.batch_size)]
    totals = {"loss": 0.0, "classification": 0.0, "prediction": 0.0, "correct": 0, "steps": 0}
    t0 = time.perf_counter()
    bar = tqdm(
        batches,
        desc=f"epoch {epoch}/{config.epochs}",
        disable=not config.progress,
        leave=False,
        unit="batch",
    )
    for batch in bar:
        if _cancelled(cancel):
            bar.close()
            return None
        idx = np.sort(batch)
        lengths = train.lengths[idx]
        tmax = int(lengths.max())
        xn = np.ascontiguousarray(train.x[idx, :tmax])
        if jitter is not None:
            xn = jitter.apply(xn, rng)
        xb = torch.from_numpy(xn).to(device)
        yb = torch.from_numpy(train.y[idx]).to(device)
        lb = torch.from_numpy(lengths).to(device)
        sums = train_batch(
            model,
            optimizer,
            xb,
            yb,
            lb,
            chunk=config.chunk,
            gamma=config.gamma,
            precision=precision,
            prediction=config.prediction,
        )
        for k in totals:
            totals[k] += sums[k] * (
                len(idx) if k in ("loss", "classification", "prediction") else 1
            )
        bar.set_postfix(loss=f"{sums['loss']:.3g}", acc=f"{sums['correct'] / sums['steps']:.3f}")
    seconds = time.perf_counter() - t0
    t1 = time.perf_counter()
    val_acc = float("nan")
    if val is not None and val.n:
        val_acc = step_accuracy(predict(model, val, precision=precision), val.y, val.lengths)
    return EpochReport(
        epoch=epoch,
        epochs=config.epochs,
        loss=totals["loss"] / n_seen,
        classification=totals["classification"] / n_seen,
        prediction=totals["prediction"] / n_seen,
        train_acc=totals["correct"] / max(totals["steps"], 1),
        val_acc=val_acc,
        seconds=seconds,
        eval_seconds=time.perf_counter() - t1,
    )


def check_trainable(train: Sequences, n_classes: int) -> None:
    """Raise :class:`TrainingError` when ``train`` cannot be trained on."""
    if train.n == 0:
        raise TrainingError("no training trajectories: the dataset (or split) is empty")
    if train.y.max() >= n_classes:
        raise TrainingError(f"labels must lie in [0, {n_classes})")
