"""Answers of the retrain routes: the job's status, and the summary the stream carries."""

from __future__ import annotations

from typing import Literal

from pydantic import MISSING, BaseModel, ConfigDict, Field

from smi_console.server.jobs import JobState
from smi_console.server.schemas.base import sometimes
from smi_console.server.schemas.models import ModelMetrics

_WAITING = "why the running retrain makes no progress (starved of CPU); null when it does"


class EpochReport(BaseModel):
    """One epoch's progress, as the trainer reported it.

    The console's trainer sends the five named keys; the trainer is pluggable
    (``TrainingJobs(target=...)``), so they are not promised, and other keys it sends are
    passed on (extra keys).
    """

    model_config = ConfigDict(extra="allow")

    epoch: int | MISSING = sometimes("epochs done (1-based)")
    epochs: int | MISSING = sometimes("epochs planned")
    loss: float | MISSING = sometimes("mean training loss of the epoch")
    train_acc: float | MISSING = sometimes("training ACC")
    val_acc: float | None | MISSING = sometimes("validation ACC; null without validation data")


class TrainOptions(BaseModel):
    """The options a retrain was started with.

    A retrain started from the page carries the request's fields (``epochs`` ..
    ``lr``) and ``base_model``; the quick preset adds ``optimizer`` and ``batch_size``.
    Other starters (the console's benchmark) give fewer, and the trainer may read more
    (extra keys), so none is promised.
    """

    model_config = ConfigDict(extra="allow")

    epochs: int | MISSING = sometimes("epochs to train")
    fine_tune: bool | MISSING = sometimes("start from the active model's weights")
    seed: int | MISSING = sometimes("seed of the split and the initialisation")
    val_fraction: float | MISSING = sometimes("share of trajectories held out for validation")
    preset: Literal["paper", "quick"] | MISSING = sometimes("recipe of a fresh model")
    hidden: int | None | MISSING = sometimes("LSTM size of a fresh model")
    lr: float | None | MISSING = sometimes("learning rate; null: the preset's")
    base_model: str | None | MISSING = sometimes(
        "folder of the model fine-tuned; null: a fresh model"
    )
    optimizer: str | MISSING = sometimes("optimizer (the quick preset: adam)")
    batch_size: int | MISSING = sometimes("trajectories per batch")
    threads: int | MISSING = sometimes("torch threads of the training process")


class CurrentModel(BaseModel):
    """The model that was active when the retrain started (the comparison's baseline).

    While the retrain runs, ``metrics`` are the ones registered with it; once a warm start
    is done, they are its measurement on the new model's validation trajectories
    (``same_split``), so the two columns of the comparison read the same trajectories.
    """

    version: str
    metrics: ModelMetrics
    same_split: bool | MISSING = sometimes(
        "true: measured on the new model's validation trajectories"
    )


class JobStatus(BaseModel):
    """The last retrain: state, progress, curves and result (``TrainingJobs.status``).

    Before the first retrain only ``state`` (``idle``) and ``history`` are sent; a
    started one adds its version, options and progress; an ended one ``finished`` and
    either ``metrics`` (done) or ``error`` (failed; cancelled: null or the exit code).
    """

    state: JobState = Field(description="idle, running, done, failed or cancelled")
    version: str | MISSING = sometimes("the version the new model is registered as")
    started: float | MISSING = sometimes("seconds since the epoch")
    options: TrainOptions | MISSING = sometimes("the options it was started with")
    data_hash: str | MISSING = sometimes("hash of the data it trains on")
    epoch: int | MISSING = sometimes("epochs done")
    epochs: int | MISSING = sometimes("epochs planned")
    history: list[EpochReport] = Field(description="every epoch's report so far")
    current: CurrentModel | None | MISSING = sometimes(
        "the model active at the start; null if none"
    )
    finished: float | MISSING = sometimes("when it ended, seconds since the epoch")
    waiting: str | None | MISSING = sometimes(_WAITING)
    metrics: ModelMetrics | MISSING = sometimes("validation metrics of the new model (done)")
    error: str | None | MISSING = sometimes("why it failed (first line: the exception)")


class JobSummary(BaseModel):
    """What the live stream and ``/api/status`` carry of the job (``TrainingJobs.summary``):
    no history, options or metrics, so its size does not grow with the epochs run."""

    state: JobState
    version: str | None = Field(description="null before the first retrain")
    epoch: int | None
    epochs: int | None
    waiting: str | None = Field(description=_WAITING)
    last: EpochReport | None = Field(description="the latest epoch's report")
    error: str | MISSING = sometimes("first line of why the last retrain failed")
