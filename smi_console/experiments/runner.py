"""Run jobs locally in worker processes or as Ray tasks; finished jobs are skipped.

Each job's result is written as soon as it finishes (see :mod:`.jobs`), so a run that
crashes or is killed can simply be started again: only the missing jobs run.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import socket
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from tqdm import tqdm

from smi_console.errors import ConfigError, SmiError
from smi_console.experiments.jobs import Job, JobResult, read_result, result_path, write_result

Backend = Literal["local", "ray"]


@dataclass(frozen=True)
class RunnerConfig:
    """How jobs are executed.

    Attributes:
        backend: ``local`` worker processes or ``ray`` tasks.
        workers: local worker processes running at once.
        threads_per_job: torch/BLAS threads inside each job.
        ray_address: ``local`` starts a Ray instance in this process; otherwise the
            address of a running cluster (``ray://host:10001`` or ``host:6379``).
        progress: show a progress bar.
    """

    backend: Backend = "local"
    workers: int = 1
    threads_per_job: int = 2
    ray_address: str = "local"
    progress: bool = True

    def __post_init__(self) -> None:
        if self.backend not in ("local", "ray"):
            raise ConfigError(f"backend must be 'local' or 'ray', got {self.backend!r}")
        if self.workers < 1 or self.threads_per_job < 1:
            raise ConfigError("workers and threads_per_job must be >= 1")


def resolve(target: str) -> Callable[[Job, str], JobResult]:
    """``"package.module:function"`` → the function (jobs are referenced by name)."""
    module, _, name = target.partition(":")
    if not name:
        raise ConfigError(f"job function must be 'module:function', got {target!r}")
    return getattr(importlib.import_module(module), name)


def _execute(target: str, job: Job, out_dir: str, threads: int, write: bool = True) -> JobResult:
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:  # pragma: no cover - torch is a hard dependency
        pass
    start = time.perf_counter()
    result = resolve(target)(job, out_dir)
    result = JobResult(
        job=result.job,
        metrics=result.metrics,
        curves=result.curves,
        seconds=time.perf_counter() - start,
        host=socket.gethostname(),
        device=result.device,
    )
    if write:  # local workers write at once; Ray results are written by the driver
        write_result(Path(out_dir), result)
    return result


def pending(jobs: Sequence[Job], out_dir: Path) -> list[Job]:
    """Jobs without a (readable) result file yet."""
    todo = []
    for job in jobs:
        path = result_path(out_dir, job)
        if path.exists():
            try:
                read_result(path)
                continue
            except SmiError:
                path.unlink()
        todo.append(job)
    return todo


def run_jobs(
    jobs: Sequence[Job], target: str, out_dir: Path, config: RunnerConfig = RunnerConfig()
) -> list[JobResult]:
    """Run every job that has no result yet; return the results of all ``jobs``.

    Args:
        jobs: the full job list of an experiment (finished ones are skipped).
        target: ``"module:function"`` taking ``(job, out_dir)`` and returning a JobResult.
        out_dir: the experiment's output folder.
        config: execution backend and parallelism.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    resolve(target)  # fail early on a bad name
    todo = pending(jobs, out_dir)
    bar = tqdm(
        total=len(jobs),
        initial=len(jobs) - len(todo),
        desc=f"{jobs[0].experiment if jobs else 'jobs'}",
        unit="job",
        disable=not config.progress,
    )
    try:
        if todo and config.backend == "local":
            _run_local(todo, target, out_dir, config, bar)
        elif todo:
            _run_ray(todo, target, out_dir, config, bar)
    finally:
        bar.close()
    return [read_result(result_path(out_dir, job)) for job in jobs]


def _run_local(
    todo: list[Job], target: str, out_dir: Path, config: RunnerConfig, bar: tqdm
) -> None:
    if config.workers == 1:
        for job in todo:
            _execute(target, job, str(out_dir), config.threads_per_job)
            bar.update(1)
        return
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=config.workers, mp_context=ctx) as pool:
        futures = {
            pool.submit(_execute, target, job, str(out_dir), config.threads_per_job) for job in todo
        }
        while futures:
            done, futures = wait(futures, return_when=FIRST_COMPLETED)
            for fut in done:
                fut.result()  # re-raise a job's error here
                bar.update(1)


def _run_ray(todo: list[Job], target: str, out_dir: Path, config: RunnerConfig, bar: tqdm) -> None:
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(
            "the Ray backend needs Ray: pip install 'smi-console[ray]' (or drop --ray)"
        ) from exc
    started_here = not ray.is_initialized()
    if started_here:
        if config.ray_address == "local":
            ray.init(
                num_cpus=max(config.workers * config.threads_per_job, 1),
                include_dashboard=False,
                log_to_driver=False,
            )
        else:
            ray.init(address=config.ray_address, log_to_driver=False)
    try:
        gpus = 1 if ray.cluster_resources().get("GPU", 0) >= 1 else 0
        task = ray.remote(num_cpus=config.threads_per_job, num_gpus=gpus)(_execute)
        refs = [
            task.remote(target, job, str(out_dir), config.threads_per_job, False) for job in todo
        ]
        while refs:
            done, refs = ray.wait(refs, num_returns=1)
            for result in ray.get(done):
                write_result(out_dir, result)
                bar.update(1)
    finally:
        if started_here:
            ray.shutdown()
