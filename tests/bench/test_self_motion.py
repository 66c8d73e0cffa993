"""The self-motion bench, briefly: the robot moves on its script, nobody touches the
patches, and the counts it reports are consistent with what happened."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from smi_console.bench import self_motion as sm
from smi_console.control.mapping import COMMAND_NAMES
from smi_console.control.safety import SafetyConfig

SECONDS = 10.0


def test_the_script_sweeps_the_arms_and_drives_and_turns_the_base():
    drive = sm.SelfMotionDrive(start_s=1.0)
    assert np.all(drive(0.5) == 0)  # before its start
    dt = 0.001
    t = np.arange(1.0, 1.0 + sm.SEGMENT_S * len(sm._SEGMENTS), dt)
    cmds = np.array([drive(x) for x in t])
    assert cmds.shape == (len(t), 2, 8)
    # both arms the same command (the left frame is the mirror image: symmetric motion)
    np.testing.assert_array_equal(cmds[:, 0, :7], cmds[:, 1, :7])
    seg = int(sm.SEGMENT_S / dt)
    vx = cmds[:seg, 1, COMMAND_NAMES.index("vx")]
    path = np.cumsum(vx) * dt
    assert path.max() == pytest.approx(sm.ARM_SWEEP_M, rel=1e-3)  # 4 cm forth ...
    assert abs(path[-1]) < 1e-6  # ... and back
    assert np.abs(cmds[..., :3]).max() <= 0.10  # within the mapping's saturations
    assert np.abs(cmds[..., 3:6]).max() <= 0.5
    wheel = cmds[:, :, COMMAND_NAMES.index("wheel")]
    assert wheel.max() == sm.WHEEL_RAD_S and wheel.min() == -sm.WHEEL_RAD_S
    assert np.any((wheel[:, 0] < 0) & (wheel[:, 1] > 0))  # turns on the spot
    # starts at the safety layer's wheel acceleration limit (at most), stops at once
    accel = SafetyConfig().max_accel[COMMAND_NAMES.index("wheel")]
    assert sm.WHEEL_ACCEL == accel
    rises = np.diff(np.abs(wheel), axis=0)
    assert rises.max() <= accel * dt + 1e-9
    assert np.all(sm.SelfMotionDrive(still=True)(5.0) == 0)


def test_onsets_count_runs_of_non_zero_ticks():
    assert sm._onsets(np.array([0, 1, 1, 0, 1, 0, 0, 1], bool)) == 3
    assert sm._onsets(np.array([1, 1], bool)) == 1
    assert sm._onsets(np.zeros(4, bool)) == 0
    assert sm._onsets(np.zeros(0, bool)) == 0


def _check_counts(counts: dict, ticks: int, seconds: float) -> None:
    assert 0 <= counts["onsets"] <= counts["ticks_nonzero"] <= ticks
    assert (counts["onsets"] > 0) == (counts["ticks_nonzero"] > 0)
    assert counts["share_of_ticks"] == pytest.approx(counts["ticks_nonzero"] / ticks)
    assert counts["per_minute"] == pytest.approx(counts["onsets"] / (seconds / 60))
    assert (counts["top_classes"] == "-") == (counts["ticks_nonzero"] == 0)


@pytest.mark.slow
def test_a_short_run_moves_the_robot_and_reports_consistent_counts():
    from smi_console.server.bootstrap import shipped_model_dir

    model = shipped_model_dir()
    if model is None:
        pytest.skip("no model ships with this installation")
    moving = sm.run_one("elastomer", SECONDS, 0, model)
    still = sm.run_one("elastomer", SECONDS, 0, model, still=True)
    ticks = int(SECONDS * 20)  # 20 Hz command ticks
    assert moving["command_ticks"] == still["command_ticks"] == ticks
    # the robot moved: 4 cm sweeps of both end effectors, 2 s of driving forward
    assert all(v > 3.0 for v in moving["ee_sweep_cm"].values())
    assert moving["base_path_cm"] > 20.0
    assert moving["ik_failures"] == 0
    assert all(v < 0.1 for v in still["ee_sweep_cm"].values())
    assert still["base_path_cm"] < 0.1
    force_stop = SafetyConfig().force_threshold_n
    for run in (moving, still):
        for side, patch in run["patches"].items():
            assert patch["pad_force_max_n"] < 1e-6, side  # nobody touched the patches
            assert patch["F_t_max_n"] < force_stop  # the pseudo-force's noise floor only
            _check_counts(patch["mapped"], ticks, SECONDS)
            _check_counts(patch["gated"], ticks, SECONDS)
            assert patch["gated"]["ticks_nonzero"] == 0  # below the safety's force stop
            assert 0.0 <= patch["classifier_not_no_touch_share"] <= 1.0
    # the accelerometers saw the robot's own motion
    for side in ("left", "right"):
        assert (
            moving["patches"][side]["accel_std_ms2"] > 3 * still["patches"][side]["accel_std_ms2"]
        )


def test_the_cli_registers_the_bench_without_importing_torch():
    code = (
        "import argparse, sys\n"
        "from smi_console.cli import bench\n"
        "p = argparse.ArgumentParser(); bench.add_parser(p.add_subparsers(dest='cmd'))\n"
        "a = p.parse_args(['bench', 'self-motion', '--support', 'pla', '--seconds', '3'])\n"
        "assert a._bench.__name__ == 'smi_console.bench.self_motion', a._bench\n"
        "assert (a.support, a.seconds, a.seed, a.model) == ('pla', 3.0, 0, None)\n"
        "assert 'torch' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
