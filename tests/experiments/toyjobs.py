"""A real, tiny job for the runner tests: seeded logistic regression on a toy problem."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from smi_console.experiments.jobs import Job, JobResult


def logistic_job(job: Job, out_dir: str) -> JobResult:
    log = Path(out_dir) / "executions.log"
    with open(log, "a") as fh:  # every execution leaves a line: the tests count them
        fh.write(f"{job.key} {os.getpid()}\n")
    time.sleep(float(job.params.get("sleep", 0.0)))
    rng = np.random.default_rng(job.seed)
    x = rng.normal(size=(200, 3))
    w_true = np.array([1.5, -2.0, 0.5])
    y = (x @ w_true + 0.3 * rng.normal(size=200) > 0).astype(float)
    w = np.zeros(3)
    acc = []
    for _ in range(int(job.params.get("epochs", 10))):
        p = 1 / (1 + np.exp(-(x @ w)))
        w -= float(job.params.get("lr", 0.5)) * x.T @ (p - y) / len(y)
        acc.append(float(np.mean((x @ w > 0) == y)))
    return JobResult(job, {"val_acc": acc[-1]}, {"val_acc": acc}, 0.0, "")
