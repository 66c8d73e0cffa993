"""A job is one (condition, seed) training run of an experiment; its result is a JSON file."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from smi_console.errors import CorruptFileError


@dataclass(frozen=True)
class Job:
    """One unit of work.

    Attributes:
        experiment: experiment name (``modality``, ``support``, ...).
        condition: condition label within the experiment (``all``, ``no-force``, ...).
        seed: training seed.
        params: JSON-serialisable arguments of the job function.
    """

    experiment: str
    condition: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """Stable file-name-safe identifier, e.g. ``no-force-s3``."""
        return f"{self.condition}-s{self.seed}"


@dataclass(frozen=True)
class JobResult:
    """What a finished job wrote.

    Attributes:
        job: the job.
        metrics: final metrics (``val_acc``, ``last_step_acc``, ...).
        curves: per-epoch series (``val_acc``, ``train_acc``, ``loss``).
        seconds: wall time of the job.
        host: machine that ran it.
        device: ``cpu`` or ``cuda``.
    """

    job: Job
    metrics: dict[str, float]
    curves: dict[str, list[float]]
    seconds: float
    host: str
    device: str = "cpu"

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_json(obj: dict[str, Any]) -> JobResult:
        job = Job(**obj["job"])
        return JobResult(
            job=job,
            metrics=dict(obj["metrics"]),
            curves={k: list(v) for k, v in obj["curves"].items()},
            seconds=float(obj["seconds"]),
            host=str(obj["host"]),
            device=str(obj.get("device", "cpu")),
        )


def result_path(out_dir: Path, job: Job) -> Path:
    """Where ``job``'s result lives under an experiment's output folder."""
    return Path(out_dir) / "jobs" / f"{job.key}.json"


def write_result(out_dir: Path, result: JobResult) -> Path:
    """Write a result atomically (temp file, fsync, rename): a crash leaves no half file."""
    path = result_path(out_dir, result.job)
    path.parent.mkdir(parents=True, exist_ok=True)
    # not *.json: a kill before the rename must leave nothing that reads as a result
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".partial")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(result.to_json(), fh, indent=1)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_result(path: Path) -> JobResult:
    """Read a result file; a corrupt one raises :class:`CorruptFileError`."""
    try:
        return JobResult.from_json(json.loads(Path(path).read_text()))
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise CorruptFileError(
            f"job result {path} is corrupt ({exc}); delete it and rerun to redo that job"
        ) from exc
