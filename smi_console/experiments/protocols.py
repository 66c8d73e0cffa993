"""The paper's investigations (section IV) as job lists, and the job that trains one run.

=============  ==========================================  ===========================
experiment     conditions                                  data
=============  ==========================================  ===========================
modality       all, no-force, no-proximity, no-accel...    17 classes, elastomer
support        elastomer, pla                              6 Torque classes × 25, each
regularizer    gamma-0.02, gamma-0                         17 classes, elastomer
operators      held-out-<operator> for every operator      17 classes, all operators
=============  ==========================================  ===========================
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from smi_console.classes import CLASS_SLUGS, TORQUE_CLASSES
from smi_console.errors import UnknownNameError
from smi_console.experiments.jobs import Job, JobResult
from smi_console.experiments.presets import Preset

ExperimentName = Literal["modality", "support", "regularizer", "operators"]
EXPERIMENTS: tuple[ExperimentName, ...] = ("modality", "support", "regularizer", "operators")
JOB_TARGET = "smi_console.experiments.protocols:train_job"


@dataclass(frozen=True)
class DatasetSpec:
    """A dataset an experiment needs (generated once into ``<out>/data/<name>``)."""

    name: str
    per_class: int | None  # None: the paper's 1038 trajectories balanced over classes
    classes: tuple[str, ...] = CLASS_SLUGS
    support: str = "elastomer"
    seed: int = 0


def datasets_for(name: str, preset: Preset) -> list[DatasetSpec]:
    """The datasets experiment ``name`` trains on."""
    if name not in EXPERIMENTS:
        raise UnknownNameError("experiment", name, EXPERIMENTS)
    if name == "support":
        return [
            DatasetSpec(f"torque-{s}", preset.support_per_class, TORQUE_CLASSES, s, seed=1)
            for s in ("elastomer", "pla")
        ]
    return [DatasetSpec("default", preset.per_class)]


def build_jobs(
    name: str,
    preset: Preset,
    data_dirs: dict[str, Path],
    *,
    seeds: int | None = None,
    epochs: int | None = None,
    operators: Sequence[str] = (),
) -> list[Job]:
    """Every (condition, seed) job of experiment ``name``."""
    n_seeds = preset.seeds if seeds is None else seeds
    base: dict[str, Any] = {
        "epochs": preset.epochs if epochs is None else epochs,
        "model": dict(preset.model),
        "batch_size": preset.batch_size,
    }
    conditions: list[tuple[str, dict[str, Any]]]
    if name == "modality":
        d = str(data_dirs["default"])
        conditions = [("all", {"data": d})] + [
            (f"no-{m}", {"data": d, "exclude": [m]}) for m in ("force", "proximity", "acceleration")
        ]
    elif name == "support":
        if epochs is None:
            base["epochs"] = preset.support_epochs
        conditions = [
            (s, {"data": str(data_dirs[f"torque-{s}"]), "classes": list(TORQUE_CLASSES)})
            for s in ("elastomer", "pla")
        ]
    elif name == "regularizer":
        d = str(data_dirs["default"])
        conditions = [
            ("gamma-0.02", {"data": d, "gamma": 0.02}),
            ("gamma-0", {"data": d, "gamma": 0.0}),
        ]
    elif name == "operators":
        d = str(data_dirs["default"])
        conditions = [(f"held-out-{op}", {"data": d, "val_operator": op}) for op in operators]
    else:
        raise UnknownNameError("experiment", name, EXPERIMENTS)
    return [
        Job(name, cond, seed, {**base, **params})
        for cond, params in conditions
        for seed in range(n_seeds)
    ]


def train_job(job: Job, out_dir: str) -> JobResult:
    """Train one run of an experiment and return its curves (a runner target).

    ``job.params``: ``data`` (store dir), ``epochs``, ``model`` (ModelConfig sizes),
    ``batch_size``, and optionally ``exclude`` (modalities), ``classes``, ``gamma``,
    ``val_operator`` (validate on that operator's trajectories, train on the others).
    """
    import torch

    from smi_console.classifier import ModelConfig, TrainConfig
    from smi_console.classifier.pipeline import TrainRequest, train_model

    p = job.params
    config = TrainConfig(
        epochs=int(p["epochs"]),
        seed=job.seed,
        gamma=float(p.get("gamma", 0.02)),
        batch_size=int(p.get("batch_size", 128)),
        progress=False,
    )
    request = TrainRequest(
        data=Path(p["data"]),
        config=config,
        classes=tuple(p.get("classes") or CLASS_SLUGS),
        exclude=tuple(p.get("exclude") or ()),
        model=ModelConfig(**p.get("model", {})),
        val_operator=p.get("val_operator"),
    )
    outcome = train_model(request)
    result, m = outcome.result, outcome.metrics
    hist = result.history
    val = [float(h["val_acc"]) for h in hist]
    reach = next((i + 1 for i, v in enumerate(val) if v >= 0.95), math.nan)
    metrics = {
        "val_acc": val[-1],
        **(
            {
                "ceiling": m.ceiling,
                "acc_after_action": m.acc_after_action,
                "last_step_acc": m.acc_last,
            }
            if m is not None
            else {}
        ),
        "best_val_acc": max(val),
        "epochs_to_95": float(reach),
        "train_seconds": float(result.seconds),
    }
    curves = {
        "val_acc": val,
        "train_acc": [float(h["train_acc"]) for h in hist],
        "loss": [float(h["loss"]) for h in hist],
    }
    device = "cuda" if torch.cuda.is_available() else "cpu"
    return JobResult(job, metrics, curves, result.seconds, "", device)
