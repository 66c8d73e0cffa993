"""Skin health on simulated recordings with injected faults, and on synthetic streams."""

import json
import time

import numpy as np
import pytest

from smi_console.errors import ConfigError, InvalidFrameError, ShapeError
from smi_console.skin.frame import CHANNELS, FRAME_WIDTH, N_CELLS, SIDES
from smi_console.skin.health import HealthMonitor, assess
from smi_console.skin.health_report import HealthConfig

PERFORM, REST = 375, 1150  # a push, then the hand lifts off and the patch rests (11 s)
CH = {name: i for i, name in enumerate(CHANNELS)}


def _record(label: str = "push", seed: int = 3) -> np.ndarray:
    """``(PERFORM + REST, 2, 301)``: both bench patches, firmware noise on, each performing
    ``label`` with its operator's hand and then lifting it off (~5 s of simulation)."""
    from smi_console.data.generate import GenerateConfig, Job, draw_schedule
    from smi_console.sim.operators import get_operator
    from smi_console.sim.performer import Performer, performer_scene
    from smi_console.sim.scene import SceneConfig

    out = []
    for side, operator in zip(SIDES, ("alice", "dana"), strict=True):
        scene = performer_scene(SceneConfig(kind="bench", side=side), get_operator(operator).hand)
        performer = Performer(scene, side)
        job = Job(0, label, side, operator, seed)
        schedule, noise_seed, rng = draw_schedule(job, GenerateConfig(per_class=1, workers=1))
        scene.reset(seed=noise_seed)
        pressed = performer.perform(schedule, rng, steps=PERFORM, warmup=40)
        hand = performer.hand
        pos, quat = scene.data.mocap_pos[hand.mocap_id].copy(), scene.data.mocap_quat[hand.mocap_id]
        normal = scene.patch_pose(side)[1][:, 2]
        rest = []
        for k in range(REST):  # lift 25 cm over 0.3 s, then keep away
            hand.set_target(scene.data, pos + normal * 0.25 * min(k, 30) / 30, quat.copy())
            rest.append(scene.step_frame()[side])
        out.append(np.concatenate([pressed, np.stack(rest)]))
    return np.stack(out, axis=1)


@pytest.fixture(scope="module")
def recording() -> np.ndarray:
    return _record()


@pytest.fixture(scope="module")
def clean(recording):
    return assess(recording)


def _col(cell: int, channel: str) -> int:
    return cell * len(CHANNELS) + CH[channel]


def _gravity_axis(frames: np.ndarray, side: int, cell: int) -> tuple[int, float]:
    """The accelerometer axis of ``cell`` that carries most of gravity at rest, and its sign."""
    a = frames[-200:, side, _col(cell, "ax") : _col(cell, "az") + 1].mean(axis=0) - 0.5
    axis = int(np.argmax(np.abs(a)))
    return axis, float(np.sign(a[axis]))


def _flags(report) -> set[tuple[str, int, str, str]]:
    return {
        (p.side, c.cell, ch.name, flag)
        for p in report.patches
        for c in p.cells
        for ch in c.channels
        for flag in ("dead", "stuck", "saturated")
        if getattr(ch, flag)
    }


def _verdicts(report, verdict: str) -> set[tuple[str, int]]:
    return {(p.side, c.cell) for p in report.patches for c in p.cells if c.verdict == verdict}


def test_clean_simulated_recording_has_no_bad_or_warn_cell(clean):
    for patch in clean.patches:
        assert patch.counts() == {"ok": N_CELLS, "warn": 0, "bad": 0}, patch.side
        assert patch.rest_s > 2.0 and patch.notes == ()
        biases = [c.accel_bias_g for c in patch.cells]
        assert all(b is not None and abs(b) < 0.1 for b in biases)  # sensitivity spread
        for cell in patch.cells:
            for ch in cell.channels:
                assert ch.noise is not None and ch.noise > 0  # every live channel is noisy
                assert abs(ch.drift_per_min) < 0.02
    assert clean.problems == () and clean.verdict == "ok"


def test_noise_floor_matches_the_firmware_in_normalised_and_physical_units(clean):
    cell = clean.patch("right").cells[10]
    fw = HealthConfig().firmware
    ax = cell.channel("ax")
    # 1.6 mg white noise, 1 mg ADC step, through the 20 Hz low-pass: ~1.0 mg per difference
    expected_g = fw.lowpass_alpha * np.hypot(fw.accel_noise_g, 0.98e-3 / np.sqrt(12))
    expected_g /= np.sqrt(2 - fw.lowpass_alpha)
    assert ax.unit == "g" and ax.noise_physical == pytest.approx(expected_g, rel=0.3)
    assert ax.noise_physical == pytest.approx(ax.noise * 2 * fw.accel_range_g)
    f1 = cell.channel("f1")
    assert f1.unit == "N" and f1.noise_physical == pytest.approx(f1.noise * fw.force_range_n)
    assert 0.0005 < f1.noise_physical < 0.004  # below the 4 mN noise: clipped at 0


def _inject(frames: np.ndarray, clean) -> tuple[np.ndarray, set, set, set]:
    """Faults on chosen cells; returns the frames, the expected flags, bad and warn cells."""
    x = frames.copy()
    n = len(x)
    L, R = 0, 1
    x[:, L, _col(5, "f2")] = 0.0  # dead: reads 0 throughout
    x[:, R, _col(12, "p")] = 0.37  # stuck mid-range
    x[:, L, _col(20, "ax")] = np.median(x[:, L, _col(20, "ax")])  # stuck at a plausible level
    x[300:, R, _col(34, "f1")] = x[300, R, _col(34, "f1")]  # freezes in a press (0.15)
    x[:, L, _col(33, "f3")] = 1.0  # saturated: pinned at full scale
    x[PERFORM:, R, _col(40, "ay")] = 1.0  # saturated after the press (+2 g clipping)
    x[:, R, _col(7, "az")] += np.linspace(0.0, 0.05, n, dtype=np.float32)  # 0.2/min
    axis, sign = _gravity_axis(frames, L, 15)
    x[:, L, _col(15, "ax") + axis] += sign * 0.4 / 4  # +0.4 g along gravity: bad bias
    axis, sign = _gravity_axis(frames, R, 25)
    warn_g = 0.18 - clean.patch("right").cells[25].accel_bias_g  # to land at +180 mg
    x[:, R, _col(25, "ax") + axis] += sign * warn_g / 4
    flags = {
        ("left", 5, "f2", "dead"),
        ("right", 12, "p", "stuck"),
        ("left", 20, "ax", "stuck"),
        ("right", 34, "f1", "stuck"),
        ("left", 33, "f3", "saturated"),
        ("right", 40, "ay", "saturated"),
    }
    bad = {(s, c) for s, c, _, _ in flags} | {("left", 15)}
    return np.clip(x, 0, 1), flags, bad, {("right", 7), ("right", 25)}


def test_injected_dead_stuck_saturated_drift_and_bias_are_found_exactly(recording, clean):
    frames, flags, bad, warn = _inject(recording, clean)
    report = assess(frames)
    assert _flags(report) == flags
    assert _verdicts(report, "bad") == bad
    assert _verdicts(report, "warn") == warn
    left, right = report.patch("left"), report.patch("right")
    assert left.cells[5].reason == "f2 dead (at 0 throughout)"
    assert right.cells[12].reason.startswith("p stuck at 0.370 throughout")
    frozen = (
        f"f1 stuck at {frames[300, 1, _col(34, 'f1')]:.3f} for {(len(frames) - 300) / 100:.1f} s"
    )
    assert right.cells[34].reason == frozen
    assert left.cells[33].reason.startswith("f3 saturated (at 1 in 100% of")
    assert right.cells[40].reason.startswith("ay saturated (at 1 in 100% of rest)")
    ramp = 0.05 / ((len(frames) - 1) / 100) * 60  # per minute
    drift = right.cells[7].channel("az").drift_per_min
    assert drift == pytest.approx(ramp, rel=0.05)
    assert right.cells[7].reason == f"az drifts {drift:+.3f}/min ({4 * drift:+.3g} g/min)"
    assert left.cells[15].accel_bias_g == pytest.approx(0.4, abs=0.05)
    assert right.cells[25].accel_bias_g == pytest.approx(0.18, abs=0.02)
    assert right.cells[40].accel_bias_g is None  # a flagged axis gives no bias
    assert len(report.problems) == len(bad) + len(warn)
    assert report.problems[0].startswith("left c05 bad: f2 dead")


def test_a_record_without_rest_still_finds_stuck_channels_and_says_what_it_skipped(
    recording, clean
):
    frames, *_ = _inject(recording, clean)
    pressed = assess(frames[:PERFORM])  # the hand is on or near both patches throughout
    for patch in pressed.patches:
        assert patch.rest_s < 1.0 and "not checked" in patch.notes[0]
        assert all(c.accel_bias_g is None for c in patch.cells)
    # Found without rest: the constant channels. Not judged: the force point at 0 (a press
    # unloads points below their tare) and the one pinned at 1 (a press can exceed 3 N).
    assert _flags(pressed) == {("right", 12, "p", "stuck"), ("left", 20, "ax", "stuck")}


def test_nan_rows_count_as_invalid_and_change_no_verdict(recording, clean):
    frames = recording.copy()
    frames[100:110, 0, 7] = np.nan
    frames[500, 1] = np.nan
    frames[600, 1, 3] = 1.5  # out of range
    valid = np.ones((len(frames), 2), bool)
    valid[200:203, 0] = False
    report = assess(frames, valid=valid)
    assert report.stream.invalid == (13, 2)
    assert report.patch("left").frames == len(frames) - 13
    assert _verdicts(report, "bad") == _verdicts(report, "warn") == set()


def test_stream_counts_sequence_gaps_rate_and_latency():
    rng = np.random.default_rng(0)
    n = 1000
    seq = np.arange(n, dtype=np.int64) + (2**32 - 300)  # uint32 wraps mid-record
    keep = np.ones(n, bool)
    keep[[50, 51, 52, 400, 700, 701, 702, 703]] = False  # 8 frames never arrive
    stamps = seq / 100.0 + rng.normal(0, 0.0005, n)  # 100 Hz, 0.5 ms jitter
    latency = rng.gamma(4.0, 2.0, n) / 1e3  # ~8 ms median
    seq, stamps, arrival = seq[keep] % 2**32, stamps[keep], (stamps + latency)[keep]
    frames = np.full((keep.sum(), 2, FRAME_WIDTH), 0.5, np.float32)
    s = assess(frames, stamps=stamps, seq=seq, arrival=arrival).stream
    assert s.drops == 8 and s.drops_from == "seq"
    assert s.duplicates == s.backwards == s.restarts == 0
    assert s.rate_hz == pytest.approx(100.0, rel=0.01)
    assert s.duration_s == pytest.approx(9.99, abs=0.01)
    lat = (arrival - stamps) * 1e3
    assert s.latency_ms.median == pytest.approx(np.median(lat))
    assert s.latency_ms.p95 == pytest.approx(np.percentile(lat, 95))
    assert s.latency_ms.max == pytest.approx(lat.max())
    assert s.problems == ()  # 0.8 % dropped, 17 ms p95: within bounds
    without_seq = assess(frames, stamps=stamps).stream
    assert without_seq.drops == 8 and without_seq.drops_from == "stamps"


def test_stream_problems_name_slow_rate_drops_repeats_and_latency():
    n = 200
    frames = np.full((n, 2, FRAME_WIDTH), 0.5, np.float32)
    stamps = np.arange(n) / 80.0
    seq = np.arange(n) * 2  # every other frame lost
    seq[10] = seq[9]
    s = assess(frames, stamps=stamps, seq=seq, arrival=stamps + 0.08).stream
    text = " | ".join(s.problems)
    assert "frame rate 80.0 Hz, expected 100 Hz" in text
    assert "frames dropped" in text and "1 sequence numbers repeated" in text
    assert "latency p95 80 ms" in text
    assert s.verdict == "warn"


def test_bad_input_raises_the_projects_errors_with_the_expected_shape():
    with pytest.raises(ShapeError, match=r"expected shape \(T, 2, 301\)"):
        assess(np.zeros((10, 301)))
    with pytest.raises(InvalidFrameError, match="at least 2 ticks"):
        assess(np.zeros((1, 2, FRAME_WIDTH)))
    with pytest.raises(InvalidFrameError, match="expected numbers"):
        assess(np.full((3, 2, FRAME_WIDTH), "a"))
    with pytest.raises(ShapeError, match=r"stamps: expected shape \(5,\)"):
        assess(np.zeros((5, 2, FRAME_WIDTH)), stamps=np.zeros(4))
    with pytest.raises(ShapeError, match="valid"):
        assess(np.zeros((5, 2, FRAME_WIDTH)), valid=np.ones((5, 3), bool))
    with pytest.raises(ConfigError, match="saturated_rest_share"):
        HealthConfig(saturated_rest_share=1.5)
    with pytest.raises(ConfigError, match="window_s"):
        HealthMonitor(window_s=0)


def test_a_frozen_stream_is_bad_in_every_cell(recording):
    frozen = np.repeat(recording[-1:], 200, axis=0)  # a driver resending one frame
    report = assess(frozen)
    assert _verdicts(report, "bad") == {(s, c) for s in SIDES for c in range(N_CELLS)}
    cell = report.patch("right").cells[3]
    assert [ch.dead or ch.stuck for ch in cell.channels] == [True] * len(CHANNELS)


def test_a_patch_without_valid_frames_is_bad_in_every_cell():
    frames = np.full((50, 2, FRAME_WIDTH), 0.5, np.float32)
    frames[:, 0] = np.nan
    report = assess(frames)
    left = report.patch("left")
    assert left.frames == 0 and left.counts()["bad"] == N_CELLS
    assert left.cells[0].reason == "no valid frames from this patch"


def test_noise_free_source_flags_a_flat_channel_only_where_the_others_vary():
    rng = np.random.default_rng(1)
    x = np.zeros((300, 2, N_CELLS, len(CHANNELS)), np.float32)  # untouched: force, p at 0
    x[..., 4:7] = 0.5 + rng.normal(0, 1e-3, (300, 2, N_CELLS, 3))  # a moving patch
    x[..., 6] += 0.25
    x[:, 1, 9, 5] = 0.5  # one accelerometer axis flat while the others move
    frames = x.reshape(300, 2, FRAME_WIDTH)
    quiet = assess(frames, config=HealthConfig(require_noise=False))
    assert _flags(quiet) == {("right", 9, "ay", "stuck")}
    noisy = assess(frames)  # expecting noise, every flat force and proximity is dead
    assert ("left", 0, "f1", "dead") in _flags(noisy)


def test_to_json_is_plain_json_with_every_cell_and_channel(recording, clean):
    frames, *_ = _inject(recording, clean)
    stamps = np.arange(len(frames)) / 100.0
    data = assess(
        frames, stamps=stamps, seq=np.arange(len(frames)), arrival=stamps + 0.01
    ).to_json()
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert set(data) == {"verdict", "patches", "stream", "problems"}
    assert data["verdict"] == "bad" and set(data["patches"]) == set(SIDES)
    left = data["patches"]["left"]
    assert left["counts"] == {"ok": 39, "warn": 0, "bad": 4}
    cell = left["cells"][5]
    assert cell["verdict"] == "bad" and list(cell["channels"]) == list(CHANNELS)
    assert cell["channels"]["f2"]["dead"] is True and cell["channels"]["f2"]["unit"] == "N"
    assert data["stream"]["latency_ms"]["median"] == pytest.approx(10.0)
    assert data["stream"]["invalid"] == {"left": 0, "right": 0}


def test_monitor_window_matches_assess_on_the_same_ticks(recording, clean):
    frames, flags, bad, warn = _inject(recording, clean)
    monitor = HealthMonitor(window_s=5.0)
    with pytest.raises(InvalidFrameError):
        monitor.report()
    for k, tick in enumerate(frames):
        monitor.push(tick, stamp=k / 100.0, seq=k, arrival=k / 100.0 + 0.005, valid=(True, True))
    assert len(monitor) == 500
    got = monitor.report()
    tail = frames[-500:]
    k = np.arange(len(frames) - 500, len(frames))
    want = assess(tail, stamps=k / 100.0, seq=k, arrival=k / 100.0 + 0.005)
    assert got.to_json() == want.to_json()
    assert got.stream.rate_hz == pytest.approx(100.0)


def test_monitor_report_over_ten_seconds_is_cheap_enough_for_one_hertz(recording):
    monitor = HealthMonitor(window_s=10.0)
    ticks = np.concatenate([recording, recording])[:1000]
    start = time.perf_counter()
    for k, tick in enumerate(ticks):
        monitor.push(tick, stamp=k / 100.0, seq=k)
    push_us = (time.perf_counter() - start) / len(ticks) * 1e6
    times = []
    for _ in range(5):
        start = time.perf_counter()
        monitor.report()
        times.append(time.perf_counter() - start)
    print(f"push {push_us:.1f} us/tick, report over 10 s {1e3 * min(times):.0f} ms")
    assert push_us < 200 and min(times) < 0.25
