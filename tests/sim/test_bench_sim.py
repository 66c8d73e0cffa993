import argparse

from smi_console.bench import sim as bench_sim


def test_bench_sim_quick_run_reports_every_variant_with_positive_speeds():
    result = bench_sim.run(argparse.Namespace(quick=True, repeats=1, json=False))
    for kind in ("bench", "robot"):
        row = result[kind]
        for variant in ("ours", "touch sensors (dome pads)", "naive (box pads, touch sensors)"):
            assert row[variant]["steps_per_cpu_s"] > 0
            assert row[variant]["contacts"] > 0  # the hand really presses
        assert isinstance(row["meets_target"], bool)
    # Touch sensors on non-overlapping sites see the same total load as the exact readout.
    assert abs(result["touch_sensor_total_error"]["dome pads"]) < 0.05
    assert result["settings"]["quick"] is True
