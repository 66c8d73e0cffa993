import argparse

import numpy as np

from smi_console.bench import generate as bench_generate
from smi_console.data.generate import GenerateConfig, plan_jobs, run_job

BASELINE = "baseline (touch sensors, one process)"


def test_bench_generate_quick_run_reports_both_variants_with_positive_numbers():
    result = bench_generate.run(argparse.Namespace(quick=True, workers=1, json=False))
    for variant in ("ours", BASELINE):
        row = result[variant]
        assert row["trajectories"] == len(bench_generate._QUICK_CLASSES)
        for key in (
            "wall_s",
            "trajectories_per_s",
            "cpu_s_per_trajectory",
            "realtime_factor",
            "projected_default_dataset_min",
        ):
            assert row[key] > 0, (variant, key)
    for key in ("speedup_wall", "speedup_cpu_per_trajectory", "projected_on_free_cores_min"):
        assert result[key] > 0
    assert isinstance(result["target_met"], bool)


def test_baseline_frames_come_from_its_touch_sensors_and_see_the_press():
    config = GenerateConfig(
        per_class=1, classes=("push",), workers=1, steps=90, warmup=20, prior_probability=0.0
    )
    job = plan_jobs(config)[0]
    performer = bench_generate.naive_performer(job.side, job.operator, config)
    signals, _ = run_job(job, config, performer=performer)
    scene = performer.scene
    touch = scene.readout(job.side).pad_forces(scene.data)
    assert touch.sum() > 1.0  # the hand presses and the touch sensors carry the load
    last = signals[-1].reshape(43, 7)
    # The firmware low-passes and adds noise; the last frame's force channels still follow
    # the touch sensors, in the firmware's normalisation (force / 3 N).
    force_norm = np.clip(touch / 3.0, 0.0, 1.0)
    assert np.abs(last[:, :3] - force_norm).max() < 0.2
    assert np.corrcoef(last[:, :3].ravel(), force_norm.ravel())[0, 1] > 0.8
