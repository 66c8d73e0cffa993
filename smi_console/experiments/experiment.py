"""Run one experiment end to end: datasets, jobs, figures, summary."""

from __future__ import annotations

import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from smi_console.errors import UnknownNameError
from smi_console.experiments.jobs import JobResult
from smi_console.experiments.presets import Preset
from smi_console.experiments.protocols import (
    EXPERIMENTS,
    JOB_TARGET,
    DatasetSpec,
    build_jobs,
    datasets_for,
)
from smi_console.experiments.report import plot_curves, write_summary
from smi_console.experiments.runner import RunnerConfig, run_jobs

TITLES = {
    "modality": "Modality ablation (cf. paper Fig. 5)",
    "support": "Soft (elastomer) vs rigid (PLA) support, Torque classes (cf. paper Fig. 7)",
    "regularizer": "Predictor regulariser: gamma = 0.02 vs 0",
    "operators": "Cross-operator generalisation: train on all but one operator",
}


@dataclass(frozen=True)
class ExperimentOutcome:
    """Where an experiment's outputs went, and its results."""

    out_dir: Path
    summary: Path
    figures: tuple[Path, ...]
    results: tuple[JobResult, ...]


def ensure_dataset(spec: DatasetSpec, path: Path, *, workers: int, progress: bool = True) -> Path:
    """Generate ``spec`` into ``path`` unless a complete store is already there.

    An incomplete store (an interrupted generation) is removed and generated again whole:
    the generator is deterministic, so the result is the same as an uninterrupted run.
    """
    from smi_console.data.generate import GenerateConfig, generate
    from smi_console.data.store import Store

    config = GenerateConfig(
        per_class=spec.per_class,
        classes=spec.classes,
        support=spec.support,  # type: ignore[arg-type]
        seed=spec.seed,
        workers=workers,
    )
    expected = sum(config.class_counts().values())
    if path.exists():
        have = len(Store.open(path, readonly=True).records())
        if have >= expected:
            return path
        import shutil

        shutil.rmtree(path)
    generate(config, path, progress=progress)
    return path


def run_experiment(
    name: str,
    preset: Preset,
    out_dir: Path,
    *,
    runner: RunnerConfig = RunnerConfig(),
    seeds: int | None = None,
    epochs: int | None = None,
    data_dir: Path | None = None,
    command: str | None = None,
) -> ExperimentOutcome:
    """Run experiment ``name`` at ``preset`` scale into ``out_dir`` (resumable)."""
    if name not in EXPERIMENTS:
        raise UnknownNameError("experiment", name, EXPERIMENTS)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data_dirs: dict[str, Path] = {}
    for spec in datasets_for(name, preset):
        if data_dir is not None and spec.name == "default":
            data_dirs[spec.name] = Path(data_dir)
            continue
        data_dirs[spec.name] = ensure_dataset(
            spec,
            out_dir.parent / "data" / _data_key(spec),
            workers=max(runner.workers, 2),
            progress=runner.progress,
        )
    operators: tuple[str, ...] = ()
    if name == "operators":
        from smi_console.data.store import Store

        operators = tuple(Store.open(data_dirs["default"], readonly=True).counts("operator"))
    jobs = build_jobs(name, preset, data_dirs, seeds=seeds, epochs=epochs, operators=operators)
    results = run_jobs(jobs, JOB_TARGET, out_dir, runner)
    figures = [
        plot_curves(results, out_dir / f"{name}.png", title=TITLES[name], reference=0.95),
    ]
    if name == "support":
        from smi_console.experiments.figures import support_traces

        figures.append(support_traces(out_dir / "support-accel.png"))
    summary = write_summary(
        out_dir,
        name=name,
        title=TITLES[name],
        results=results,
        command=command or shlex.join(["smi-console", *sys.argv[1:]]),
        seconds=time.perf_counter() - t0,
        figures=figures,
    )
    return ExperimentOutcome(out_dir, summary, tuple(figures), tuple(results))


def _data_key(spec: DatasetSpec) -> str:
    scale = "paper" if spec.per_class is None else f"{spec.per_class}pc"
    return f"{spec.name}-{spec.support}-{scale}-seed{spec.seed}"
