"""Safety layer between the mapping and the robot: stops, watchdog, e-stop, rate limits.

Every command passes :meth:`SafetyMonitor.gate` once per control tick. In order:

1. **E-stop** (latched by :meth:`~SafetyMonitor.estop` until
   :meth:`~SafetyMonitor.release`): all commands 0.
2. **Watchdog**: no well-formed skin frame for more than ``watchdog_timeout_s``: all 0.
3. **Malformed frames** (wrong shape, NaN/inf, outside [0, 1]) reported through
   :meth:`~SafetyMonitor.frame`: all 0 until ``recovery_frames`` good frames in a row.
4. **Stop per side** on No touch (averaged p(no-touch) >= ``no_touch_prob``) or a
   pseudo-force below ``force_threshold_n``.
5. **Locked commands** (the base lock, ``gate(locked=...)``): held at 0 on both sides.
6. **Limits**: each command clipped to ``max_velocity`` and its change per tick to
   ``max_accel / rate``. Stops (1-5) are immediate: they bypass the acceleration limit.

Each trip of 1-3 is counted and kept as a :class:`SafetyEvent` (the most recent
``max_events``).
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass
from typing import Literal

import numpy as np

from smi_console.errors import ConfigError, InvalidFrameError
from smi_console.skin.frame import FRAME_SHAPE, validate_frames

from .mapping import COMMAND_NAMES, N_COMMANDS

EventKind = Literal["watchdog", "malformed", "estop", "release"]


@dataclass(frozen=True)
class SafetyConfig:
    """Thresholds and limits of the safety layer.

    Attributes:
        force_threshold_n: a side stops while its averaged ``|F_t|`` (N) is below this.
        no_touch_prob: a side stops while its averaged p(no-touch) is at least this.
        watchdog_timeout_s: all commands stop when no good frame came for longer (s).
        recovery_frames: good frames in a row needed to clear a malformed-frame fault.
        rate_hz: control rate the acceleration limit is applied at (Hz).
        max_velocity: per command, the largest magnitude let through (command units).
        max_accel: per command, the largest change per second (command units / s). The
            wheel's 12.5 rad/s^2 is 1.0 m/s^2 at the 8 cm rim, the linear acceleration
            limit of PAL Robotics' PMB2 base (TIAGo's; ``mobile_base_controller.yaml`` of
            pal-robotics/pmb2_robot). An earlier 40 rad/s^2 (3.2 m/s^2) had no source, and
            it tore the cart's grips out of the grippers when the push started
            (docs/demos.md).
        max_events: how many recent events are kept (counts are kept for all).
    """

    force_threshold_n: float = 0.5
    no_touch_prob: float = 0.5
    watchdog_timeout_s: float = 0.1
    recovery_frames: int = 5
    rate_hz: float = 20.0
    max_velocity: tuple[float, ...] = (0.10, 0.10, 0.10, 0.5, 0.5, 0.5, 0.04, 4.0)
    max_accel: tuple[float, ...] = (1.0, 1.0, 1.0, 5.0, 5.0, 5.0, 0.4, 12.5)
    max_events: int = 200

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_accel"):
            vals = getattr(self, name)
            if len(vals) != N_COMMANDS or min(vals) <= 0:
                raise ConfigError(
                    f"{name}: need {N_COMMANDS} positive values for {COMMAND_NAMES}, got {vals}"
                )
        if self.watchdog_timeout_s <= 0 or self.rate_hz <= 0:
            raise ConfigError("watchdog_timeout_s and rate_hz must be positive")
        if self.recovery_frames < 1 or self.force_threshold_n < 0:
            raise ConfigError("recovery_frames must be >= 1 and force_threshold_n >= 0")


@dataclass(frozen=True)
class SafetyEvent:
    """One safety trip: when (loop time, s), what, and a human-readable detail."""

    t: float
    kind: EventKind
    detail: str


@dataclass(frozen=True)
class SafetyState:
    """What the safety layer decided at the last tick (immutable, for snapshots).

    Attributes:
        estop: the e-stop is latched.
        watchdog: frames are overdue.
        malformed: a malformed-frame fault is active.
        side_stopped: per side (left, right), stopped by No touch or low force.
        side_stale: per side, stopped because that patch sent no frame for longer than
            the watchdog's timeout (the other patch still delivers).
        counts: number of trips per event kind since construction.
        last_event: the most recent event, if any.
    """

    estop: bool
    watchdog: bool
    malformed: bool
    side_stopped: tuple[bool, bool]
    counts: dict[str, int]
    last_event: SafetyEvent | None
    side_stale: tuple[bool, bool] = (False, False)

    @property
    def all_stopped(self) -> bool:
        """Whether every command is forced to zero."""
        return self.estop or self.watchdog or self.malformed


class SafetyMonitor:
    """Gates the ``(2, 8)`` commands each control tick; see the module docstring."""

    def __init__(self, config: SafetyConfig | None = None) -> None:
        self.config = config or SafetyConfig()
        self._vmax = np.asarray(self.config.max_velocity)
        self._dmax = np.asarray(self.config.max_accel) / self.config.rate_hz
        self.events: deque[SafetyEvent] = deque(maxlen=self.config.max_events)
        self.counts: Counter[str] = Counter()
        self._estop = False
        self.reset()

    def reset(self, t: float = 0.0) -> None:
        """Clear faults and the rate limiter (the e-stop latch and counts stay)."""
        self._last_good = t
        self._good_run = self.config.recovery_frames
        self._watchdog = False
        self._prev = np.zeros((2, N_COMMANDS))
        self._side_stopped = (True, True)
        self._side_stale = (False, False)

    def _event(self, t: float, kind: EventKind, detail: str) -> None:
        self.counts[kind] += 1
        self.events.append(SafetyEvent(t, kind, detail))

    def estop(self, t: float, reason: str = "e-stop pressed") -> None:
        """Latch the e-stop: every command stays 0 until :meth:`release`."""
        if not self._estop:
            self._event(t, "estop", reason)
        self._estop = True

    def release(self, t: float) -> None:
        """Release a latched e-stop (commands then ramp up under the limits)."""
        if self._estop:
            self._event(t, "release", "e-stop released")
        self._estop = False
        self._prev[:] = 0.0

    def overdue(self, t: float) -> bool:
        """Whether the watchdog's timeout has passed without a good frame, and the gate
        has not stopped the commands for it yet (the loop then gates at once)."""
        late = t - self._last_good > self.config.watchdog_timeout_s + 1e-9
        return late and not self._watchdog

    @property
    def estopped(self) -> bool:
        """Whether the e-stop is latched."""
        return self._estop

    def frame(self, frames: np.ndarray | None, t: float) -> np.ndarray | None:
        """Check one skin tick; return it as ``(2, 301)`` float32, or ``None`` if unusable.

        ``None`` in means no frame arrived this tick (the watchdog decides). A malformed
        frame is counted, reported and not used.
        """
        if frames is None:
            return None
        try:
            arr = np.asarray(frames)
            if arr.shape != FRAME_SHAPE:
                raise InvalidFrameError(f"expected shape {FRAME_SHAPE}, got {arr.shape}")
            arr = validate_frames(arr, name="skin frame")
        except (InvalidFrameError, TypeError, ValueError) as exc:
            if self._good_run > 0:
                self._event(t, "malformed", str(exc))
            self._good_run = 0
            return None
        self._last_good = t
        self._good_run += 1
        return arr

    def gate(
        self,
        commands: np.ndarray,
        t: float,
        no_touch_prob: np.ndarray | None = None,
        force_n: np.ndarray | None = None,
        side_ok: np.ndarray | None = None,
        *,
        locked: tuple[int, ...] = (),
    ) -> np.ndarray:
        """The commands that may be sent at loop time ``t``.

        Args:
            commands: ``(2, 8)`` mapped commands (rows left, right).
            t: loop time (s), the same clock as :meth:`frame`.
            no_touch_prob: ``(2,)`` averaged p(no-touch) per side, if known.
            force_n: ``(2,)`` averaged ``|F_t|`` per side (N), if known.
            side_ok: ``(2,)`` whether each patch delivered a frame within the watchdog's
                timeout (a patch that went silent stops its side only).
            locked: command columns held at zero on both sides (the base lock: the
                wheel); they stop at once, like the other stops, and start again from
                zero under the acceleration limit once freed.
        """
        cmd = np.array(commands, dtype=np.float64, copy=True).reshape(2, N_COMMANDS)
        cmd[~np.isfinite(cmd)] = 0.0
        age = t - self._last_good
        overdue = age > self.config.watchdog_timeout_s + 1e-9
        if overdue and not self._watchdog:
            self._event(t, "watchdog", f"no good skin frame for {age * 1e3:.0f} ms")
        self._watchdog = overdue
        malformed = self._good_run < self.config.recovery_frames
        if self._estop or overdue or malformed:
            self._prev[:] = 0.0
            self._side_stopped = (True, True)
            return self._prev.copy()
        stop = np.zeros(2, dtype=bool)
        stale = np.zeros(2, dtype=bool) if side_ok is None else ~np.asarray(side_ok, bool)
        self._side_stale = (bool(stale[0]), bool(stale[1]))
        stop |= stale
        if no_touch_prob is not None:
            stop |= np.asarray(no_touch_prob, dtype=np.float64) >= self.config.no_touch_prob
        if force_n is not None:
            stop |= np.asarray(force_n, dtype=np.float64) < self.config.force_threshold_n
        cmd[stop] = 0.0
        cmd = np.clip(cmd, -self._vmax, self._vmax)
        step = np.clip(cmd - self._prev, -self._dmax, self._dmax)
        out = np.where(stop[:, None], 0.0, self._prev + step)
        if locked:
            out[:, list(locked)] = 0.0
        out = np.where(np.abs(out) < 1e-12, 0.0, out)
        self._prev = out
        self._side_stopped = (bool(stop[0]), bool(stop[1]))
        return out.copy()

    def state(self) -> SafetyState:
        """An immutable summary for snapshots."""
        return SafetyState(
            estop=self._estop,
            watchdog=self._watchdog,
            malformed=self._good_run < self.config.recovery_frames,
            side_stopped=self._side_stopped,
            counts=dict(self.counts),
            last_event=self.events[-1] if self.events else None,
            side_stale=self._side_stale,
        )


def stop_reasons(state: SafetyState) -> list[str]:
    """Human-readable list of what currently stops motion."""
    out = [n for n, on in (("e-stop", state.estop), ("watchdog", state.watchdog)) if on]
    if state.malformed:
        out.append("malformed frames")
    for side, on, stale in zip(
        ("left", "right"), state.side_stopped, state.side_stale, strict=True
    ):
        if stale and not state.all_stopped:
            out.append(f"{side}: patch silent")
        elif on and not state.all_stopped:
            out.append(f"{side}: no touch / low force")
    return out
