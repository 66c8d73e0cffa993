"""Answers of the model registry: versions with their validation metrics."""

from __future__ import annotations

from pydantic import MISSING, BaseModel, ConfigDict, Field

from smi_console.server.schemas.base import sometimes


class ReplayCounts(BaseModel):
    """What a quick update trained on (``classifier.replay.ReplayPlan``)."""

    new: int = Field(description="training trajectories the base model did not know")
    replayed: int = Field(description="known ones drawn for replay (each epoch's draw)")
    known: int = Field(description="known training trajectories there were to draw from")
    pool: int | MISSING = sometimes(
        "with a replay drawn each epoch: the known trajectories each epoch draws from"
    )
    each_epoch: bool | MISSING = sometimes("the replay was drawn afresh each epoch")


class ModelMetrics(BaseModel):
    """Validation metrics of a model, as the page compares them.

    The named keys are the console's own (``registry.normalize_metrics``, the retrain's
    result); a checkpoint's ``model.json`` brings more (``val_acc``, ``validation``,
    training times, ...), which are passed on as they are (extra keys).
    """

    model_config = ConfigDict(extra="allow")

    acc: float | None | MISSING = sometimes("validation ACC (eq. 11); null when not known")
    ceiling: float | None | MISSING = sometimes(
        "share of steps at or after the action: what the data allow"
    )
    acc_after_action: float | None | MISSING = sometimes(
        "ACC over the steps at or after the action"
    )
    acc_last: float | None | MISSING = sometimes("ACC at the last step")
    per_class: list[float | None] | MISSING = sometimes(
        "per-class ACC in class order; null for a class without validation samples"
    )
    confusion: list[list[int]] | MISSING = sometimes("[true][predicted] counts of valid steps")
    n_val: int | MISSING = sometimes("validation trajectories (a retrain's result)")
    epochs: int | MISSING = sometimes("epochs trained")
    data_hash: str | MISSING = sometimes("hash of the data trained on (a retrain's result)")
    seconds: float | MISSING = sometimes("the retrain's training time (a retrain's result)")
    replay: ReplayCounts | MISSING = sometimes(
        "a quick update's trajectories: new since the base model, replayed, known"
    )
    comparison: Verdict | MISSING = sometimes(
        "a warm start's verdict beside its base model, on the known and the new validation "
        "trajectories (classifier.compare)"
    )


class ModelEntry(BaseModel):
    """One registered model version (``registry.ModelVersion``)."""

    version: str = Field(description="v0001, v0002, ...")
    path: str = Field(description="folder holding the checkpoint")
    data_hash: str = Field(description='hash of the dataset it was trained on ("" if unknown)')
    metrics: ModelMetrics
    created: float = Field(description="seconds since the epoch")
    note: str = Field(description="where it came from: shipped, retrain, from <folder>")


class ModelList(BaseModel):
    """Every registered version, newest first, and the active one."""

    active: str | None = Field(description="the active version; null when none is")
    items: list[ModelEntry]


class ComparedPart(BaseModel):
    """Both models on one part of the validation trajectories."""

    n_val: int = Field(description="trajectories in the part")
    current: ModelMetrics = Field(description="the base (active) model")
    new: ModelMetrics = Field(description="the new model")


class Verdict(BaseModel):
    """Whether the new model is better than its base (``classifier.compare``)."""

    better: bool = Field(description="the verdict Activate follows")
    rule: str = Field(description="the rule, in words")
    known: ComparedPart | MISSING = sometimes(
        "on the validation trajectories the lineage's first model knew"
    )
    fresh: ComparedPart | MISSING = sometimes(
        "on the validation recordings made since the lineage's first model"
    )


ModelMetrics.model_rebuild()
