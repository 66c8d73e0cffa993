"""Skin health: dead, stuck and saturated channels, noise, drift, accelerometer bias, stream.

:func:`assess` checks a recording ``(T, 2, 301)``; :class:`HealthMonitor` keeps a sliding
window of a live stream and checks it on demand. Both return a
:class:`~smi_console.skin.health_report.HealthReport`. All statistics are numpy over
``(ticks, 43 cells, 7 channels)``; no Python loop runs over ticks or values.

What tells the flags apart on this data (firmware.py): every channel gets white noise
before the ADC and the 20 Hz low-pass, so a live channel changes every sample, even an
untouched force point (its noise is clipped at 0 but half of it is above) or a proximity
sensor that sees nothing. An exactly constant value is therefore never a quiet sensor;
only the rails (0, 1) can repeat legitimately: a force point beyond its 3 N range, a
high-gain proximity sensor in contact. Those are told apart by *rest*: ticks when fewer
than ``touch_cells`` cells see contact or something near and the patch is still.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from smi_console.errors import ConfigError, InvalidFrameError, ShapeError
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import CHANNELS, FRAME_WIDTH, N_CELLS, N_CHANNELS, SIDES, Side
from smi_console.skin.health_report import (
    UNITS,
    CellHealth,
    ChannelHealth,
    HealthConfig,
    HealthReport,
    PatchHealth,
    Percentiles,
    StreamHealth,
    Verdict,
)

__all__ = ["HealthConfig", "HealthMonitor", "HealthReport", "assess"]


def assess(
    frames: np.ndarray,
    *,
    stamps: np.ndarray | None = None,
    seq: np.ndarray | None = None,
    arrival: np.ndarray | None = None,
    valid: np.ndarray | None = None,
    config: HealthConfig | None = None,
) -> HealthReport:
    """Check a recording of both patches.

    Flags per channel, over the patch's valid ticks (ADC steps and noise from firmware.py;
    *rest*: see the module docstring; a *run*: identical consecutive samples):

    - **dead**: an accelerometer or proximity channel that never leaves its floor (within
      ``floor_lsb`` steps of 0, constant to ``flat_lsb`` steps), or any channel with a run
      at 0 lasting ``stuck_run_s``. For force points only runs within rest count: a press
      elsewhere unloads a point below its tare, which reads 0 while the patch is touched.
    - **stuck**: not dead; constant to ``flat_lsb`` steps over the record at a level off
      the rails, or a run off the rails lasting ``stuck_run_s``: the firmware's noise
      (>= 1.2 steps RMS everywhere) never leaves a live channel unchanged for that long.
    - **saturated**: not dead or stuck; within ``rail_lsb`` steps of 0 or 1 in
      ``saturated_rest_share`` of the rest ticks (no load or object explains it at rest),
      or, for the accelerometer, in ``saturated_all_share`` of all ticks (contact motions
      stay far below its 2 g range). A force point beyond its 3 N range or a proximity
      sensor in contact reads 1 legitimately, so without rest those are not judged.

    Warnings: noise floor (from rest) above ``noise_warn_factor`` times the firmware's;
    a least-squares slope over rest (spanning ``drift_min_span_s``) beyond
    ``drift_warn_per_min`` and ``drift_sigmas`` standard errors, unless half the cells'
    same channel drift the same way (then it is the patch's problem, not a cell's);
    accelerometer ``|mean a| - 1 g`` at rest beyond ``accel_bias_warn_g`` (bad beyond
    ``accel_bias_bad_g``). With ``config.require_noise=False`` (noise-free sources) only
    the constant-over-the-record rules apply, and only where the same channel varies in
    most other cells. The patch's ``notes`` say what could not be checked.

    Args:
        frames: ``(T, 2, 301)`` values in [0, 1] (left, right); a patch row with NaN or
            values outside [0, 1] counts as invalid.
        stamps: ``(T,)`` sensor timestamps (s); NaN where unknown.
        seq: ``(T,)`` sequence numbers (uint32 wrap handled); NaN where unknown.
        arrival: ``(T,)`` arrival times on the stamps' clock (s), for the latency.
        valid: ``(T,)`` or ``(T, 2)`` whether each tick (patch) was delivered.
        config: thresholds.

    Raises:
        ShapeError: an array has the wrong shape.
        InvalidFrameError: fewer than 2 ticks, or values that are not numbers.
    """
    cfg = config or HealthConfig()
    x, ok = _frames(frames, valid)
    n = len(x)
    stamps, seq, arrival = (
        _vector(v, n, k)
        for k, v in zip(("stamps", "seq", "arrival"), (stamps, seq, arrival), strict=True)
    )
    t = _time_axis(n, stamps, seq, cfg)
    patches = tuple(
        _patch_health(
            x[ok[:, k], k].reshape(-1, N_CELLS, N_CHANNELS),
            t[ok[:, k]],
            np.flatnonzero(ok[:, k]),
            side,
            cfg,
        )
        for k, side in enumerate(SIDES)
    )
    stream = _stream_health(stamps, seq, arrival, ok, cfg)
    problems = [
        f"{p.side} c{c.cell:02d} {c.verdict}: {c.reason}"
        for verdict in ("bad", "warn")
        for p in patches
        for c in p.cells
        if c.verdict == verdict
    ]
    problems += [text for p in patches for text in p.problems]
    return HealthReport(patches, stream, tuple(problems) + stream.problems)  # type: ignore[arg-type]


class HealthMonitor:
    """A sliding window of a live stream for :func:`assess`, e.g. for a console panel.

    :meth:`push` copies one tick into ring buffers (O(1), no loop over values);
    :meth:`report` assesses the window, oldest tick first. One report over 10 s of both
    patches takes ~40 ms on one core (``tests/skin/test_health.py`` measures it), so a
    report a second costs ~4 % of a core.

    Drift is judged only over ``config.drift_min_span_s`` (10 s) of rest, so a window
    shorter than that plus a little rest margin reports no drift.

    Args:
        window_s: length of the window (s) at the firmware's rate.
        config: thresholds (its ``firmware.rate_hz`` sizes the window).
    """

    def __init__(self, window_s: float = 10.0, *, config: HealthConfig | None = None) -> None:
        self.config = config or HealthConfig()
        if not window_s > 0:
            raise ConfigError(f"HealthMonitor.window_s must be > 0, got {window_s}")
        self.capacity = max(2, round(window_s * self.config.firmware.rate_hz))
        self._frames = np.zeros((self.capacity, len(SIDES), FRAME_WIDTH), np.float32)
        self._meta = np.full((self.capacity, 3), np.nan)  # stamp, seq, arrival
        self._valid = np.zeros((self.capacity, len(SIDES)), bool)
        self._pushed = 0

    def __len__(self) -> int:
        return min(self._pushed, self.capacity)

    def clear(self) -> None:
        """Forget every tick."""
        self._pushed = 0

    def push(
        self,
        frames_tick: np.ndarray,
        stamp: float | None = None,
        seq: int | None = None,
        arrival: float | None = None,
        valid: bool | tuple[bool, bool] | None = None,
    ) -> None:
        """Add one tick: ``(2, 301)`` values and what is known about it."""
        arr = np.asarray(frames_tick)
        if arr.shape != (len(SIDES), FRAME_WIDTH):
            raise ShapeError(f"frames_tick: expected shape (2, {FRAME_WIDTH}), got {arr.shape}")
        i = self._pushed % self.capacity
        self._frames[i] = arr
        self._meta[i] = [np.nan if v is None else float(v) for v in (stamp, seq, arrival)]
        self._valid[i] = True if valid is None else valid
        self._pushed += 1

    def report(self) -> HealthReport:
        """Assess the window (raises :class:`InvalidFrameError` before 2 ticks)."""
        n = len(self)
        if n < 2:
            raise InvalidFrameError(f"HealthMonitor: need at least 2 ticks, have {n}")
        order = (np.arange(n) + (self._pushed - n)) % self.capacity
        meta = self._meta[order]
        known = [None if np.isnan(meta[:, j]).all() else meta[:, j] for j in range(3)]
        return assess(
            self._frames[order],
            stamps=known[0],
            seq=known[1],
            arrival=known[2],
            valid=self._valid[order],
            config=self.config,
        )


def _frames(frames: np.ndarray, valid: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(frames)
    if x.ndim != 3 or x.shape[1:] != (len(SIDES), FRAME_WIDTH):
        raise ShapeError(
            f"frames: expected shape (T, 2, {FRAME_WIDTH}) (ticks, left/right, values), got {x.shape}"
        )
    if not np.issubdtype(x.dtype, np.number):
        raise InvalidFrameError(f"frames: expected numbers, got dtype {x.dtype}")
    if len(x) < 2:
        raise InvalidFrameError(f"frames: need at least 2 ticks to assess, got {len(x)}")
    x = x.astype(np.float32, copy=False)
    with np.errstate(invalid="ignore"):
        ok = ((x >= 0) & (x <= 1)).all(axis=2)  # NaN compares False: invalid
    if valid is not None:
        v = np.asarray(valid)
        if v.shape not in ((len(x),), (len(x), len(SIDES))):
            raise ShapeError(f"valid: expected shape ({len(x)},) or ({len(x)}, 2), got {v.shape}")
        ok &= v.astype(bool)[:, None] if v.ndim == 1 else v.astype(bool)
    return x, ok


def _vector(v: np.ndarray | None, n: int, name: str) -> np.ndarray | None:
    if v is None:
        return None
    arr = np.asarray(v)
    if arr.shape != (n,):
        raise ShapeError(f"{name}: expected shape ({n},) like the frames' ticks, got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.number):
        raise InvalidFrameError(f"{name}: expected numbers, got dtype {arr.dtype}")
    return arr.astype(np.float64)


def _seq_steps(seq: np.ndarray) -> np.ndarray:
    """Differences of the known sequence numbers, as signed uint32 steps (wrap handled)."""
    q = seq[np.isfinite(seq)].astype(np.int64)
    d = np.diff(q) & 0xFFFFFFFF
    return np.where(d >= 1 << 31, d - (1 << 32), d)


def _time_axis(
    n: int, stamps: np.ndarray | None, seq: np.ndarray | None, cfg: HealthConfig
) -> np.ndarray:
    """Seconds of each tick: timestamps, else sequence numbers, else the tick index."""
    if stamps is not None and np.isfinite(stamps).all():
        return stamps - stamps[0]
    if seq is not None and np.isfinite(seq).all():
        return np.concatenate([[0], np.cumsum(_seq_steps(seq))]) / cfg.firmware.rate_hz
    return np.arange(n) / cfg.firmware.rate_hz


def _patch_health(
    x: np.ndarray, t: np.ndarray, index: np.ndarray, side: Side, cfg: HealthConfig
) -> PatchHealth:
    if len(x) < 2:
        no = tuple(
            CellHealth(i, "bad", "no valid frames from this patch", None, ())
            for i in range(N_CELLS)
        )
        return PatchHealth(side, len(x), 0.0, no, ("fewer than 2 valid frames: nothing checked",))
    s = patch_stats(x, t, np.diff(index) == 1, cfg)
    notes = []
    if not s.rest_ok:
        notes.append(
            f"{s.rest_s:.1f} s of rest (< {cfg.min_rest_s:g} s without contact): dead force "
            "points, saturation, noise, drift and accelerometer bias not checked"
        )
    elif s.drift is None:
        notes.append(f"rest spans < {cfg.drift_min_span_s:g} s: drift not checked")
    common = [] if s.common_drift is None else s.common_drift.tolist()
    problems = tuple(
        f"{side}: {name} drifts {d:+.3f}/min on most cells (something near, or a common drift)"
        for name, d in zip(CHANNELS, common, strict=False)
        if not math.isnan(d)
    )
    cells = tuple(_cell(i, s, cfg) for i in range(N_CELLS))
    return PatchHealth(side, len(x), s.rest_s, cells, tuple(notes), problems)


def _opt(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def _cell(i: int, s: PatchStats, cfg: HealthConfig) -> CellHealth:
    phys = s.scales.physical
    drift = np.full(N_CHANNELS, np.nan) if s.drift is None else s.drift[i]
    channels = tuple(
        ChannelHealth(
            name=CHANNELS[c],
            dead=bool(s.dead[i, c]),
            stuck=bool(s.stuck[i, c]),
            saturated=bool(s.saturated[i, c]),
            level=float(s.level[i, c]),
            noise=_opt(s.noise[i, c]),
            noise_physical=_opt(s.noise[i, c] * phys[c]),
            unit=UNITS[c],
            drift_per_min=_opt(drift[c]),
            drift_physical_per_min=_opt(drift[c] * phys[c]),
            rail_share=float(s.rail_share[i, c]),
        )
        for c in range(N_CHANNELS)
    )
    bad, warn = [], []
    run_s = s.run_s[i]
    for c, name in enumerate(CHANNELS):
        if s.dead[i, c]:
            how = "throughout" if s.flat[i, c] else f"for {run_s[c]:.1f} s"
            bad.append(f"{name} dead (at 0 {how})")
        elif s.stuck[i, c]:
            flat = s.flat[i, c]
            how = "throughout" if flat else f"for {run_s[c]:.1f} s"
            value = s.level[i, c] if flat else s.run_value[i, c]
            bad.append(f"{name} stuck at {value:.3f} {how}")
        elif s.saturated[i, c]:
            rail = 1 if s.sat_high[i, c] else 0
            of = "rest" if s.sat_at_rest[i, c] else "the record"
            bad.append(f"{name} saturated (at {rail} in {s.sat_share[i, c]:.0%} of {of})")
        if s.noisy[i, c]:
            warn.append(
                f"{name} noisy ({s.noise[i, c] / s.scales.noise[c]:.1f}x the firmware's noise)"
            )
        if s.drifting[i, c]:
            warn.append(
                f"{name} drifts {drift[c]:+.3f}/min ({drift[c] * phys[c]:+.3g} {UNITS[c]}/min)"
            )
    bias = _opt(s.bias[i])
    if bias is not None and abs(bias) >= cfg.accel_bias_warn_g:
        text = f"accelerometer off gravity by {bias * 1e3:+.0f} mg at rest"
        (bad if abs(bias) >= cfg.accel_bias_bad_g else warn).append(text)
    verdict: Verdict = "bad" if bad else "warn" if warn else "ok"
    return CellHealth(i, verdict, "; ".join(bad + warn) or "ok", bias, channels)


def _stream_health(
    stamps: np.ndarray | None,
    seq: np.ndarray | None,
    arrival: np.ndarray | None,
    ok: np.ndarray,
    cfg: HealthConfig,
) -> StreamHealth:
    n = len(ok)
    invalid = (int(n - ok[:, 0].sum()), int(n - ok[:, 1].sum()))
    out: dict = {}
    rate_hz = cfg.firmware.rate_hz
    intervals = np.zeros(0)
    if stamps is not None:
        known = stamps[np.isfinite(stamps)]
        intervals = np.diff(known)
        if len(known) >= 2:
            out["duration_s"] = float(known[-1] - known[0])
            median = float(np.median(intervals))
            out["rate_hz"] = 1.0 / median if median > 0 else None
            out["interval_ms"] = Percentiles.of(intervals * 1e3)
    if seq is not None and np.isfinite(seq).sum() >= 2:
        d = _seq_steps(seq)
        jump = np.abs(d) > cfg.max_seq_jump
        out.update(
            drops=int((d[(d > 1) & ~jump] - 1).sum()),
            drops_from="seq",
            duplicates=int((d == 0).sum()),
            backwards=int(((d < 0) & ~jump).sum()),
            restarts=int(jump.sum()),
        )
    elif out.get("rate_hz"):
        periods = np.rint(intervals * out["rate_hz"]) - 1
        out.update(drops=int(periods[periods > 0].sum()), drops_from="stamps")
    if stamps is not None and arrival is not None:
        lat = (arrival - stamps) * 1e3
        out["latency_ms"] = Percentiles.of(lat[np.isfinite(lat)])
    problems = []
    rate = out.get("rate_hz")
    if rate is not None and abs(rate / rate_hz - 1) > cfg.rate_tolerance:
        problems.append(f"stream: frame rate {rate:.1f} Hz, expected {rate_hz:g} Hz")
    drops = out.get("drops") or 0
    if drops > cfg.drop_warn_share * (n + drops):
        problems.append(f"stream: {drops} frames dropped ({drops / (n + drops):.1%})")
    for key, what in (
        ("duplicates", "repeated"),
        ("backwards", "out of order"),
        ("restarts", "restarts"),
    ):
        if out.get(key):
            problems.append(f"stream: {out[key]} sequence numbers {what}")
    lat = out.get("latency_ms")
    if lat is not None and lat.p95 > cfg.latency_warn_ms:
        problems.append(
            f"stream: latency p95 {lat.p95:.0f} ms (median {lat.median:.0f}, max {lat.max:.0f})"
        )
    for side, k in zip(SIDES, invalid, strict=True):
        if k > cfg.drop_warn_share * n:
            problems.append(
                f"{side}: {k} of {n} frames invalid (NaN, out of [0, 1] or not delivered)"
            )
    return StreamHealth(frames=n, invalid=invalid, problems=tuple(problems), **out)


class Scales(NamedTuple):
    """Per channel of a cell ``(7,)``, from the firmware config."""

    lsb: np.ndarray  # one ADC step (normalised)
    physical: np.ndarray  # physical units per normalised unit (N, fs, g)
    noise: np.ndarray  # the noise first differences should show (normalised)


def firmware_scales(fw: FirmwareConfig) -> Scales:
    """ADC step, physical scale and expected noise floor of each channel under ``fw``.

    The noise is the firmware's white noise plus its ADC step's ``lsb^2 / 12``, after its
    first-order low-pass: first differences of an AR(1) output with ``rho = 1 - alpha``
    imply a white-noise std (1.4826 MAD / sqrt 2) of ``alpha sigma / sqrt(2 - alpha)``.
    """
    bits = np.array([fw.force_bits] * 3 + [fw.prox_bits] + [fw.accel_bits] * 3, float)
    lsb = 1.0 / (2.0**bits - 1.0)
    physical = np.array([fw.force_range_n] * 3 + [1.0] + [2.0 * fw.accel_range_g] * 3)
    sigma = np.array(
        [fw.force_noise_n / fw.force_range_n] * 3
        + [fw.prox_noise]
        + [fw.accel_noise_g / (2.0 * fw.accel_range_g)] * 3
    )
    sigma = np.sqrt(sigma**2 + lsb**2 / 12) if fw.noise else lsb / math.sqrt(12)
    a = fw.lowpass_alpha
    return Scales(lsb, physical, sigma * a / math.sqrt(2.0 - a))


class PatchStats(NamedTuple):
    """What :func:`patch_stats` finds; ``(43, 7)`` per cell and channel unless noted."""

    scales: Scales
    level: np.ndarray  # (lower) median value
    flat: np.ndarray  # constant to flat_lsb steps over the record
    run_s: np.ndarray  # longest run of identical samples behind dead/stuck (s)
    run_value: np.ndarray  # the value of that run
    dead: np.ndarray
    stuck: np.ndarray
    saturated: np.ndarray
    sat_share: np.ndarray  # share at a rail behind the saturated flag
    sat_at_rest: np.ndarray  # that share is of the rest ticks (else of all ticks)
    sat_high: np.ndarray  # at the upper rail more often than at the lower
    rail_share: np.ndarray  # share of all samples at a rail
    noise: np.ndarray  # noise floor (normalised), NaN with < 2 differences
    noisy: np.ndarray
    drift: np.ndarray | None  # normalised per minute over rest; None without enough rest
    drifting: np.ndarray
    common_drift: np.ndarray | None  # (7,) the patch's common drift per minute, NaN if none
    bias: np.ndarray  # (43,) accelerometer |mean a| - 1 g at rest, NaN where unknown
    rest_s: float  # rest in the record (s)
    rest_ok: bool  # at least min_rest_s of it


def patch_stats(
    x: np.ndarray, t: np.ndarray, adjacent: np.ndarray, cfg: HealthConfig
) -> PatchStats:
    """The statistics of one patch (rules: :func:`assess`).

    Args:
        x: ``(n, 43, 7)`` the patch's valid frames, ``n >= 2``.
        t: ``(n,)`` their times (s).
        adjacent: ``(n - 1,)`` whether frames ``k`` and ``k + 1`` were consecutive ticks.
        cfg: thresholds.
    """
    sc, rate = firmware_scales(cfg.firmware), cfg.firmware.rate_hz
    level = _median0(x)
    low, high = x <= cfg.rail_lsb * sc.lsb, x >= 1 - cfg.rail_lsb * sc.lsb
    flat = x.max(axis=0) - x.min(axis=0) <= cfg.flat_lsb * sc.lsb
    floor, pinned = x.max(axis=0) <= cfg.floor_lsb * sc.lsb, level >= 1 - cfg.rail_lsb * sc.lsb
    runs = _run_lengths(x[1:] == x[:-1])  # one value throughout a run: one class too
    zero_run = np.where(low[1:], runs, 0).max(axis=0)
    mid = np.where(low[1:] | high[1:], 0, runs)
    mid_end = mid.argmax(axis=0)
    mid_run = np.take_along_axis(mid, mid_end[None], axis=0)[0]
    n_run = cfg.stuck_run_s * rate - 1  # runs count repeats: n identical samples, n - 1
    suspect = (flat & ~pinned) | (zero_run >= n_run) | (mid_run >= n_run)
    rest = _rest(x, ~suspect, cfg)
    rest_ok = bool(rest.sum() >= cfg.min_rest_s * rate)
    force = np.arange(N_CHANNELS) < 3
    if cfg.require_noise:
        # A force point unloaded by a press elsewhere reads below its tare: 0 is legitimate
        # while the patch is touched, so its zero runs count at rest only.
        rest_zero = np.zeros_like(zero_run)
        if rest_ok:
            f = x[rest][:, :, 0:3]
            at_zero = (f[1:] == f[:-1]) & (f[1:] <= cfg.rail_lsb * sc.lsb[0:3])
            rest_zero[:, 0:3] = _run_lengths(at_zero).max(axis=0)
        zero_run = np.where(force, rest_zero, zero_run)
        dead = (~force & floor & flat) | (zero_run >= n_run)
        stuck = ~dead & ((flat & ~floor & ~pinned) | (mid_run >= n_run))
    else:
        peers = (~flat).mean(axis=0) >= 0.5  # the same channel varies in most cells
        dead = floor & flat & peers
        stuck = flat & ~floor & ~pinned & peers
        low = low & ~force & (np.arange(N_CHANNELS) != 3)  # a noise-free floor sits at 0
    run_value = np.take_along_axis(x[1:], mid_end[None], axis=0)[0]
    run_s = (np.where(dead, zero_run, mid_run) + 1) / rate
    live = ~(dead | stuck)

    rail = low | high
    rail_share = rail.mean(axis=0)
    rest_share = rail[rest].mean(axis=0) if rest_ok else np.zeros_like(rail_share)
    sat_at_rest = live & rest_ok & (rest_share >= cfg.saturated_rest_share)
    accel = np.arange(N_CHANNELS) >= 4
    saturated = sat_at_rest | (live & accel & (rail_share >= cfg.saturated_all_share))
    usable = live & ~saturated

    # The noise floor from first differences of consecutive ticks (at rest when possible).
    d = np.diff(x, axis=0)[adjacent & rest[1:] & rest[:-1] if rest_ok else adjacent]
    noise = np.full(level.shape, np.nan)
    if len(d) >= 2:
        noise = 1.4826 * _median0(np.abs(d - _median0(d))) / math.sqrt(2)
    noisy = usable & rest_ok & (noise > cfg.noise_warn_factor * sc.noise)
    bias, drift, drifting, common = _at_rest(x[rest], t[rest], usable, rest_ok, cfg)
    return PatchStats(
        sc, level, flat, run_s, run_value, dead, stuck, saturated,
        np.where(sat_at_rest, rest_share, rail_share), sat_at_rest,
        high.mean(axis=0) >= low.mean(axis=0), rail_share,
        noise, noisy, drift, drifting, common, bias, float(rest.sum() / rate), rest_ok,
    )  # fmt: skip


def _at_rest(
    xr: np.ndarray, tr: np.ndarray, usable: np.ndarray, rest_ok: bool, cfg: HealthConfig
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None]:
    """Accelerometer bias ``(43,)`` (g) and :func:`_drift` over the rest ticks."""
    bias = np.full(N_CELLS, np.nan)
    if not rest_ok:
        return bias, None, np.zeros(usable.shape, bool), None
    xr = xr.astype(np.float64)
    a = (xr[:, :, 4:7].mean(axis=0) - 0.5) * 2.0 * cfg.firmware.accel_range_g
    bias = np.where(usable[:, 4:7].all(axis=1), np.linalg.norm(a, axis=1) - 1.0, np.nan)
    if tr[-1] - tr[0] < cfg.drift_min_span_s:
        return bias, None, np.zeros(usable.shape, bool), None
    return bias, *_drift(xr, tr, usable, cfg)


def _drift(
    xr: np.ndarray, tr: np.ndarray, usable: np.ndarray, cfg: HealthConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per minute over the rest ticks: each channel's drift, whether it drifts, and the
    patch's common drift per channel ``(7,)`` (NaN where there is none).

    A channel drifts when its slope reaches ``drift_warn_per_min`` and ``drift_sigmas``
    standard errors. When half the cells' same channel drift the same way the change is
    common (a hand approaching below the proximity threshold, the patch turning, a
    temperature change): no single cell's fault, so it is reported on the patch instead.
    """
    slope, se = _slope(tr, xr)
    rho = 1.0 - cfg.firmware.lowpass_alpha  # the filter correlates the residuals
    se *= math.sqrt((1 + rho) / (1 - rho))
    moving = usable & (np.abs(slope) * 60.0 >= cfg.drift_warn_per_min)
    moving &= np.abs(slope) > cfg.drift_sigmas * se
    same_way = np.maximum((moving & (slope > 0)).sum(axis=0), (moving & (slope < 0)).sum(axis=0))
    common = same_way >= np.maximum(0.5 * usable.sum(axis=0), 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # no moving cell in a channel
        typical = np.nanmedian(np.where(moving, slope, np.nan), axis=0)
    return slope * 60.0, moving & ~common, np.where(common, typical * 60.0, np.nan)


def _rest(x: np.ndarray, live: np.ndarray, cfg: HealthConfig) -> np.ndarray:
    """``(n,)`` ticks when fewer than ``touch_cells`` live cells see contact or something
    near and the patch is still, kept ``rest_margin_s`` away from any other tick."""
    touched = ((x[:, :, 0:3] > cfg.force_touch) & live[:, 0:3]).any(axis=2)
    touched |= (x[:, :, 3] > cfg.prox_near) & live[:, 3]
    busy = touched.sum(axis=1) >= cfg.touch_cells
    acc = live[:, 4:7].all(axis=1)
    if acc.any():
        g = (x[:, acc, 4:7] - 0.5) * (2.0 * cfg.firmware.accel_range_g)
        busy |= np.abs(np.median(np.linalg.norm(g, axis=2), axis=1) - 1.0) > cfg.still_g
    k = round(cfg.rest_margin_s * cfg.firmware.rate_hz)
    if k and busy.any():
        c = np.concatenate([[0], np.cumsum(busy)])
        i = np.arange(len(busy))
        busy = c[np.minimum(i + k + 1, len(busy))] - c[np.maximum(i - k, 0)] > 0
    return ~busy


def _median0(a: np.ndarray) -> np.ndarray:
    """The lower median along axis 0 (a partition: ~4x faster than ``np.median``)."""
    k = (len(a) - 1) // 2
    return np.partition(a, k, axis=0)[k]


def _run_lengths(mask: np.ndarray) -> np.ndarray:
    """Along axis 0, the length of the run of True that ends at each index (0 where False)."""
    if len(mask) == 0:
        return np.zeros(mask.shape, np.int32)
    idx = np.arange(1, len(mask) + 1, dtype=np.int32).reshape((-1,) + (1,) * (mask.ndim - 1))
    last_false = np.maximum.accumulate(np.where(mask, 0, idx), axis=0)
    return idx - last_false


def _slope(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares slope of ``x`` (n, ...) over ``t`` (n,) and its standard error."""
    tc = t - t.mean()
    stt = float(tc @ tc)
    xc = x - x.mean(axis=0)
    slope = np.tensordot(tc, xc, axes=(0, 0)) / stt
    resid = xc - tc[:, None, None] * slope
    var = (resid**2).sum(axis=0) / max(len(t) - 2, 1)
    return slope, np.sqrt(var / stt)
