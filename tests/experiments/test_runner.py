import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from smi_console.errors import ConfigError
from smi_console.experiments.jobs import Job, read_result, result_path
from smi_console.experiments.report import condition_table, plot_curves, write_summary
from smi_console.experiments.runner import RunnerConfig, run_jobs

TARGET = "tests.experiments.toyjobs:logistic_job"


def _jobs(n_seeds=3, **params):
    return [
        Job("toy", cond, seed, {"lr": lr, **params})
        for cond, lr in (("fast", 0.8), ("slow", 0.05))
        for seed in range(n_seeds)
    ]


def _executions(out: Path) -> list[str]:
    log = out / "executions.log"
    return log.read_text().split()[::2] if log.exists() else []


def test_runner_writes_one_result_per_job_and_skips_finished_ones(tmp_path):
    jobs = _jobs()
    results = run_jobs(jobs, TARGET, tmp_path, RunnerConfig(progress=False))
    assert [r.job.key for r in results] == [j.key for j in jobs]
    assert all(result_path(tmp_path, j).exists() for j in jobs)
    fast = [r.metrics["val_acc"] for r in results if r.job.condition == "fast"]
    slow = [r.metrics["val_acc"] for r in results if r.job.condition == "slow"]
    assert min(fast) > max(slow) - 0.05  # the faster learner is ahead after 10 epochs
    assert len(_executions(tmp_path)) == 6
    run_jobs(jobs, TARGET, tmp_path, RunnerConfig(progress=False))
    assert len(_executions(tmp_path)) == 6  # nothing ran twice


def test_a_corrupt_result_file_is_redone(tmp_path):
    jobs = _jobs(1)
    run_jobs(jobs, TARGET, tmp_path, RunnerConfig(progress=False))
    result_path(tmp_path, jobs[0]).write_text("{ not json")
    run_jobs(jobs, TARGET, tmp_path, RunnerConfig(progress=False))
    assert _executions(tmp_path).count(jobs[0].key) == 2
    assert read_result(result_path(tmp_path, jobs[0])).metrics["val_acc"] > 0.5


def test_killed_run_resumes_with_only_the_missing_jobs(tmp_path):
    script = (
        "import sys; from pathlib import Path; sys.path.insert(0, %r)\n"
        "from tests.experiments.test_runner import _jobs, TARGET\n"
        "from smi_console.experiments.runner import run_jobs, RunnerConfig\n"
        "run_jobs(_jobs(3, sleep=0.4), TARGET, Path(%r), RunnerConfig(progress=False))\n"
    ) % (str(Path(__file__).parents[2]), str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.time() + 60
    while time.time() < deadline and len(list((tmp_path / "jobs").glob("*.json"))) < 2:
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    done_before = {p.stem for p in (tmp_path / "jobs").glob("*.json")}
    assert 2 <= len(done_before) < 6
    run_jobs(_jobs(3, sleep=0.0), TARGET, tmp_path, RunnerConfig(progress=False))
    ran = _executions(tmp_path)
    assert len({p.stem for p in (tmp_path / "jobs").glob("*.json")}) == 6
    for key in done_before:
        assert ran.count(key) == 1  # finished jobs were not rerun


def test_parallel_local_workers_give_the_same_results(tmp_path):
    a = run_jobs(_jobs(2), TARGET, tmp_path / "a", RunnerConfig(progress=False))
    b = run_jobs(_jobs(2), TARGET, tmp_path / "b", RunnerConfig(workers=2, progress=False))
    assert [r.curves for r in a] == [r.curves for r in b]


def test_report_writes_table_figure_and_summary(tmp_path):
    results = run_jobs(_jobs(3), TARGET, tmp_path, RunnerConfig(progress=False))
    rows = condition_table(results)
    assert [r["condition"] for r in rows] == ["fast", "slow"]
    assert rows[0]["seeds"] == 3 and rows[0]["std"] >= 0
    png = plot_curves(results, tmp_path / "fig.png", title="toy")
    assert png.stat().st_size > 5000
    md = write_summary(
        tmp_path,
        name="toy",
        title="Toy",
        results=results,
        command="pytest",
        seconds=1.0,
        figures=[png],
    )
    text = md.read_text()
    assert "| fast | 3 |" in text and "torch" in text and "fig.png" in text
    curves = json.loads((tmp_path / "curves.json").read_text())
    assert len(curves) == 6


def test_bad_runner_settings_raise_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match="local' or 'ray"):
        RunnerConfig(backend="slurm")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="module:function"):
        run_jobs(_jobs(1), "no_colon", tmp_path)


def test_ray_backend_runs_jobs_on_a_local_ray_instance(tmp_path):
    pytest.importorskip("ray")
    jobs = _jobs(1)
    results = run_jobs(
        jobs,
        TARGET,
        tmp_path,
        RunnerConfig(backend="ray", workers=2, threads_per_job=1, progress=False),
    )
    assert len(results) == 2 and all(result_path(tmp_path, j).exists() for j in jobs)
    local = run_jobs(jobs, TARGET, tmp_path / "local", RunnerConfig(progress=False))
    assert [r.curves for r in results] == [r.curves for r in local]


def test_curve_spread_is_the_mean_std_over_seeds_of_the_last_half():
    from smi_console.experiments.jobs import JobResult
    from smi_console.experiments.report import curve_spread

    def res(seed, curve):
        job = Job(experiment="t", condition="c", seed=seed, params={})
        return JobResult(
            job=job,
            metrics={"val_acc": curve[-1]},
            curves={"val_acc": curve},
            seconds=0.0,
            host="h",
        )

    a, b = [0.0, 0.0, 0.5, 0.5], [0.0, 1.0, 0.5, 0.7]
    # last half: epochs 2-3; std (ddof 1) over the two seeds: 0 and 0.1414
    assert curve_spread([res(0, a), res(1, b)]) == pytest.approx(np.sqrt(0.02) / 2)
    assert curve_spread([res(0, a)]) == 0.0
    assert condition_table([res(0, a), res(1, b)])[0]["curve_std"] == pytest.approx(
        0.0707, abs=1e-4
    )


def test_the_summary_reports_the_ceiling_beside_the_final_acc(tmp_path):
    from smi_console.experiments.jobs import JobResult

    def res(cond, seed, acc, ceiling, after):
        job = Job(experiment="t", condition=cond, seed=seed, params={})
        metrics = {"val_acc": acc, "ceiling": ceiling, "acc_after_action": after}
        return JobResult(job, metrics, {"val_acc": [acc / 2, acc]}, 0.0, "h")

    results = [res("a", 0, 0.5, 0.8, 0.6), res("a", 1, 0.6, 0.9, 0.7), res("b", 0, 0.4, 0.8, 0.5)]
    rows = condition_table(results)
    assert rows[0]["ceiling"] == pytest.approx(0.85)
    assert rows[0]["acc_after_action"] == pytest.approx(0.65)
    assert rows[1]["ceiling"] == 0.8 and rows[1]["acc_after_action"] == 0.5
    md = write_summary(
        tmp_path, name="t", title="T", results=results, command="pytest", seconds=0.0, figures=[]
    )
    text = md.read_text()
    assert "| mean | ceiling | ACC after action |" in text
    assert "| a | 2 | 0.5500 | 0.8500 | 0.6500 |" in text and "| b | 1 | 0.4000 | 0.8000 |" in text
    assert "action step" in text
    assert plot_curves(results, tmp_path / "c.png", title="t").stat().st_size > 5000
    toy = condition_table([JobResult(Job("t", "c", 0), {"val_acc": 0.5}, {}, 0.0, "h")])
    assert toy[0]["ceiling"] is None  # a job that does not report it
