"""The types of a skin-health check: its settings and its report (plain JSON via ``to_json``).

:func:`smi_console.skin.health.assess` fills them; the CLI and the console panel read them.
Cells are in the canonical frame order of :mod:`smi_console.skin.frame` (cell ``i`` of the
left patch is the mirror image of cell ``i`` of the right one), channels ``f1 f2 f3 p ax
ay az``. Normalised values are the frame's [0, 1]; physical units are N (force), the
fraction of full scale ``fs`` (proximity: the firmware gives no distance unit) and g
(acceleration).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from smi_console.errors import ConfigError
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import SIDES, Side

Verdict = Literal["ok", "warn", "bad"]
VERDICTS: tuple[Verdict, ...] = ("ok", "warn", "bad")
UNITS: tuple[str, ...] = ("N", "N", "N", "fs", "g", "g", "g")  # per channel, physical units

_DEFAULT_FW = FirmwareConfig()


@dataclass(frozen=True)
class HealthConfig:
    """Thresholds of the health check; each says where its number comes from.

    ADC steps (``*_lsb``) and noise levels are read from ``firmware`` (firmware.py), so a
    patch with other converters or noise needs only its own :class:`FirmwareConfig`.
    """

    firmware: FirmwareConfig = field(default_factory=FirmwareConfig)  # ranges, bits, noise
    # Every live sensor shows noise (firmware.py adds it to each channel before the ADC, and
    # real sensors have it), so an exactly constant channel is faulty even if all cells are.
    # False for noise-free sources (FirmwareConfig(noise=False)): a flat channel is then
    # faulty only when the same channel varies in most other cells of the patch.
    require_noise: bool = True
    flat_lsb: float = 1.0  # "constant": peak-to-peak within one ADC step (firmware bits)
    floor_lsb: float = 1.0  # "at its floor": never above one ADC step over zero
    # Identical consecutive values for this long, away from the rails, cannot be a live
    # sensor: the firmware's noise (>= 1.2 ADC steps RMS on every channel) changes each
    # sample. ASSUMPTION: 1 s (a source repeating frames on a drop repeats a few, not 100).
    stuck_run_s: float = 1.0
    rail_lsb: float = 0.5  # "at a rail": within half an ADC step of 0 or 1 (clipping)
    # Saturated: at a rail in this share of the rest ticks (nothing touches the patch, so no
    # load can explain it). ASSUMPTION: 0.9; a live force or proximity floor is within half
    # a step of 0 in up to ~45 % of rest samples (the firmware clips its noise at 0).
    saturated_rest_share: float = 0.9
    # Accelerometers also when at a rail in this share of all ticks: contact motions stay far
    # below its 2 g range (docs/sensor-model.md). ASSUMPTION: 0.98, a tap may clip briefly.
    saturated_all_share: float = 0.98
    # Contact: a force point above 30 mN, 7.5x the firmware's 4 mN force noise.
    force_touch: float = 7.5 * _DEFAULT_FW.force_noise_n / _DEFAULT_FW.force_range_n
    # Something near: proximity above 5x the firmware's proximity noise (0.2 % of full scale;
    # a hand ~45 mm away).
    prox_near: float = 5.0 * _DEFAULT_FW.prox_noise
    # A tick is busy when this many cells see contact or something near. ASSUMPTION: a hand
    # covers several cells; one or two cells above threshold at rest are sensor faults.
    touch_cells: int = 3
    # Still: the patch's median |a| within 50 mg of 1 g (30x the 1.6 mg accelerometer noise;
    # ASSUMPTION that the robot's own accelerations above it are motion, not rest).
    still_g: float = 0.05
    # Rest excludes this long around busy ticks: the elastomer support rings down and the
    # 20 Hz firmware filter settles (ASSUMPTION, seen in the simulation: ~0.3 s).
    rest_margin_s: float = 0.5
    min_rest_s: float = 1.0  # rest needed for the rest-only checks (ASSUMPTION)
    # Noisy: the rest noise floor above 4x what firmware.py's noise and ADC step give
    # (ASSUMPTION: 4x, since force and proximity noise is clipped at 0 and reads lower).
    noise_warn_factor: float = 4.0
    # Drifting: a baseline slope over 2 % of full scale a minute (60 mN/min force, 80 mg/min
    # acceleration; ASSUMPTION) and beyond ``drift_sigmas`` standard errors of the slope.
    drift_warn_per_min: float = 0.02
    drift_sigmas: float = 6.0
    # Rest span needed to judge a drift. ASSUMPTION: 10 s; baseline drift is slow, and over a
    # few seconds a hand approaching below ``prox_near`` looks the same.
    drift_min_span_s: float = 10.0
    # Accelerometer |mean a| - 1 g at rest: the firmware's own devices stay within 3 std of
    # its sensitivity spread (3 %, i.e. 90 mg on the gravity axis) plus 3 std of its zero-g
    # bias (10 mg): 120 mg; beyond that warn.
    accel_bias_warn_g: float = 3 * _DEFAULT_FW.accel_gain_spread + 3 * _DEFAULT_FW.accel_bias_g
    accel_bias_bad_g: float = 0.25  # ASSUMPTION: a quarter g off is a broken or loose part
    rate_tolerance: float = 0.05  # frame rate within 5 % of the firmware's (ASSUMPTION)
    drop_warn_share: float = 0.01  # dropped or invalid frames above 1 % warn (ASSUMPTION)
    # ASSUMPTION: 50 ms, five frames; the network source waits 30 ms for a late frame.
    latency_warn_ms: float = 50.0
    max_seq_jump: int = 10_000  # a larger sequence jump is a restart (sources.network's)

    def __post_init__(self) -> None:
        positive = ("flat_lsb", "floor_lsb", "stuck_run_s", "rail_lsb", "force_touch")
        positive += ("prox_near", "still_g", "min_rest_s", "noise_warn_factor")
        positive += ("drift_warn_per_min", "drift_sigmas", "drift_min_span_s")
        positive += ("accel_bias_warn_g", "accel_bias_bad_g", "rate_tolerance")
        positive += ("drop_warn_share", "latency_warn_ms")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"HealthConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("saturated_rest_share", "saturated_all_share"):
            if not 0 < getattr(self, name) <= 1:
                raise ConfigError(
                    f"HealthConfig.{name} must be in (0, 1], got {getattr(self, name)}"
                )
        if self.rest_margin_s < 0:
            raise ConfigError(f"HealthConfig.rest_margin_s must be >= 0, got {self.rest_margin_s}")
        if not 1 <= self.touch_cells <= 43:
            raise ConfigError(
                f"HealthConfig.touch_cells must be in [1, 43], got {self.touch_cells}"
            )
        if self.max_seq_jump < 1:
            raise ConfigError(f"HealthConfig.max_seq_jump must be >= 1, got {self.max_seq_jump}")


@dataclass(frozen=True)
class ChannelHealth:
    """One channel of one cell over the record.

    Attributes:
        name: ``f1 f2 f3 p ax ay az``.
        dead, stuck, saturated: the flags (rules in :func:`~smi_console.skin.health.assess`).
        level: median value (normalised).
        noise: noise floor, the std that first differences imply (1.4826 MAD / sqrt 2),
            normalised; from rest ticks when there are enough, else from all.
        noise_physical: the same in ``unit``.
        unit: physical unit (N, fs, g).
        drift_per_min: baseline slope over the rest ticks (normalised per minute); ``None``
            without enough rest.
        drift_physical_per_min: the same in ``unit`` per minute.
        rail_share: share of the valid samples within half an ADC step of 0 or 1.
    """

    name: str
    dead: bool
    stuck: bool
    saturated: bool
    level: float
    noise: float | None
    noise_physical: float | None
    unit: str
    drift_per_min: float | None
    drift_physical_per_min: float | None
    rail_share: float


@dataclass(frozen=True)
class CellHealth:
    """One cell: its seven channels, its accelerometer bias and a verdict.

    Attributes:
        cell: index in the canonical cell order (0-42).
        verdict: ``bad`` (a dead, stuck or saturated channel, or the accelerometer far off
            gravity), ``warn`` (noisy, drifting, or the accelerometer beyond its spec), ``ok``.
        reason: one line saying why (``ok`` when nothing was found).
        accel_bias_g: ``|mean a| - 1`` g over the rest ticks; ``None`` without enough rest or
            with a flagged accelerometer channel.
        channels: the seven channels in frame order.
    """

    cell: int
    verdict: Verdict
    reason: str
    accel_bias_g: float | None
    channels: tuple[ChannelHealth, ...]

    def channel(self, name: str) -> ChannelHealth:
        """The channel called ``name`` (``f1`` ... ``az``)."""
        return next(c for c in self.channels if c.name == name)


@dataclass(frozen=True)
class PatchHealth:
    """One patch over the record.

    Attributes:
        side: ``left`` or ``right``.
        frames: valid frames of this patch.
        rest_s: seconds of rest (no contact, nothing near, still) the rest-only checks used.
        cells: the 43 cells in canonical order.
        notes: what could not be checked and why.
        problems: what is wrong with the patch as a whole (a drift common to most cells).
    """

    side: Side
    frames: int
    rest_s: float
    cells: tuple[CellHealth, ...]
    notes: tuple[str, ...] = ()
    problems: tuple[str, ...] = ()

    @property
    def verdict(self) -> Verdict:
        """The worst cell verdict."""
        return _worst(c.verdict for c in self.cells)

    def counts(self) -> dict[str, int]:
        """Cells per verdict."""
        return {v: sum(c.verdict == v for c in self.cells) for v in VERDICTS}


@dataclass(frozen=True)
class Percentiles:
    """Median, 95th percentile and maximum of a sample (ms)."""

    median: float
    p95: float
    max: float

    @staticmethod
    def of(values: np.ndarray) -> Percentiles | None:
        """Of ``values`` (``None`` when empty)."""
        if len(values) == 0:
            return None
        med, p95 = np.percentile(values, [50, 95])
        return Percentiles(float(med), float(p95), float(np.max(values)))


@dataclass(frozen=True)
class StreamHealth:
    """The frame stream: rate, drops and latency.

    Attributes:
        frames: ticks in the record.
        invalid: per patch (left, right), ticks without a usable frame (NaN, out of [0, 1],
            or marked not delivered).
        duration_s: last minus first timestamp; ``None`` without timestamps.
        rate_hz: 1 / median interval between timestamps; ``None`` without them.
        interval_ms: intervals between timestamps.
        drops: frames missing, from sequence-number gaps (or, without them, from timestamp
            gaps of several periods); ``None`` when neither is given.
        drops_from: ``seq``, ``stamps`` or ``None``.
        duplicates: repeated sequence numbers; ``backwards``: sequence numbers going back.
        restarts: sequence jumps beyond ``max_seq_jump`` (a sender restart).
        latency_ms: arrival minus timestamp (same clock assumed); ``None`` without arrivals.
        problems: what is out of bounds, one line each.
    """

    frames: int
    invalid: tuple[int, int]
    duration_s: float | None = None
    rate_hz: float | None = None
    interval_ms: Percentiles | None = None
    drops: int | None = None
    drops_from: Literal["seq", "stamps"] | None = None
    duplicates: int = 0
    backwards: int = 0
    restarts: int = 0
    latency_ms: Percentiles | None = None
    problems: tuple[str, ...] = ()

    @property
    def verdict(self) -> Verdict:
        """``warn`` when there is a problem (the stream itself is never ``bad``)."""
        return "warn" if self.problems else "ok"


@dataclass(frozen=True)
class HealthReport:
    """Both patches, the stream and a summary list of problems."""

    patches: tuple[PatchHealth, PatchHealth]
    stream: StreamHealth
    problems: tuple[str, ...]

    @property
    def verdict(self) -> Verdict:
        """The worst of the patches' and the stream's verdicts."""
        return _worst([p.verdict for p in self.patches] + [self.stream.verdict])

    def patch(self, side: str) -> PatchHealth:
        """The patch ``side`` (``left`` or ``right``)."""
        return self.patches[SIDES.index(side)]  # type: ignore[arg-type]

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types (dicts, lists, str, int, float, bool, None)."""
        return {
            "verdict": self.verdict,
            "patches": {p.side: _patch_json(p) for p in self.patches},
            "stream": _stream_json(self.stream),
            "problems": list(self.problems),
        }


def _worst(verdicts: Any) -> Verdict:
    return max(verdicts, key=VERDICTS.index, default="ok")


def _patch_json(p: PatchHealth) -> dict[str, Any]:
    return {
        "side": p.side,
        "frames": p.frames,
        "rest_s": p.rest_s,
        "verdict": p.verdict,
        "counts": p.counts(),
        "notes": list(p.notes),
        "problems": list(p.problems),
        "cells": [
            {
                "cell": c.cell,
                "verdict": c.verdict,
                "reason": c.reason,
                "accel_bias_g": c.accel_bias_g,
                "channels": {
                    ch.name: {k: v for k, v in vars(ch).items() if k != "name"} for ch in c.channels
                },
            }
            for c in p.cells
        ],
    }


def _stream_json(s: StreamHealth) -> dict[str, Any]:
    out = {k: v for k, v in vars(s).items() if k not in ("interval_ms", "latency_ms")}
    out["invalid"] = dict(zip(SIDES, s.invalid, strict=True))
    out["problems"] = list(s.problems)
    for name in ("interval_ms", "latency_ms"):
        pct = getattr(s, name)
        out[name] = None if pct is None else vars(pct).copy()
    out["verdict"] = s.verdict
    return out
