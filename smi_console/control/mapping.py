"""From class probabilities to the eight commands of one patch (paper eqs. 9-10).

Each patch operates its own side of the robot. For command ``i`` with the class pair
``(c_i+, c_i-)``::

    a_i = k_i(+/-) * min(F_t, F_max_i) * (p(c_i+) - p(c_i-))

where ``p`` is the classifier output averaged over the last ``window`` 100 Hz steps with
equal weights, and ``F_t`` the magnitude of the patch's pseudo-force averaged over the same
steps. ``F_max_i`` (``force_cap``, optional, default none) is the top of the force range
of the motions that drive command ``i``, for which its gain ``k_i`` is calibrated: a
harder press speeds that command no further, and a motion of another, harder kind (a
push, F_t ~ 20 N) cannot turn the classifier's residual probability of a lighter one (a
grab, 6-14 N; measured F_t in ``mapping.toml``) into a full-speed command. ``k_i`` may
differ per direction (``gain_negative``, optional, default ``gain``): ``k_i+`` where the
difference is positive, ``k_i-`` where it is negative, so a pair of classes whose motions
load the patch with very different forces (the wheel's push, F_t ~ 20 N, and pull,
~ 2.5 N) gives the same command (before the deadzone) for the same probability at each
one's own force. A per-command deadzone and saturation follow; the deadzone may differ
per direction too (``deadzone_negative``, default ``deadzone``): scaled with the gain, it
keeps the same ``F_t * (p(c_i+) - p(c_i-))`` inside it in both directions, so the larger
gain does not lift an untouched patch's residual (F_t ~ 0.2 N) out of it. Commands are
produced at ``rate_hz`` (20 Hz by default: one command per 5 frames).

The gains, deadzones, saturations and the class-to-command table live in
``mapping.toml`` beside this module (documented there); :meth:`MappingConfig.load` reads it
or any file of the same form.
"""

from __future__ import annotations

import tomllib
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from smi_console.classes import CLASS_SLUGS, NO_TOUCH, class_index
from smi_console.errors import ConfigError, ShapeError, UnknownNameError, check_choice
from smi_console.skin.frame import Side, side_index

COMMAND_NAMES: tuple[str, ...] = ("vx", "vy", "vz", "wx", "wy", "wz", "gripper", "wheel")
N_COMMANDS = len(COMMAND_NAMES)
DEFAULT_MAPPING_PATH = Path(__file__).with_name("mapping.toml")
DeadzoneMode = Literal["shift", "cut"]
DEADZONE_MODES: tuple[DeadzoneMode, ...] = ("shift", "cut")


@dataclass(frozen=True)
class MappingConfig:
    """Gains, deadzones, saturations and the class table of the mapping.

    Attributes:
        rate_hz: command rate (Hz); the classifier runs at 100 Hz.
        window: number of classifier steps averaged per command (equal weights).
        deadzone_mode: ``shift`` (continuous, reduced by the deadzone) or ``cut``.
        positive: per command, the class slug that drives it positive.
        negative: per command, the class slug that drives it negative.
        gains: per command ``k_i`` (command unit per newton); with ``gains_negative``, the
            gain of the positive direction (``p(c_i+) > p(c_i-)``).
        gains_negative: per command, the gain where ``p(c_i-) > p(c_i+)`` (command unit per
            newton); empty = ``gains`` (one gain per command, as in eq. 10).
        deadzones: per command, magnitudes at or below this become 0 (command unit); with
            ``deadzones_negative``, those of the positive direction.
        deadzones_negative: per command, the deadzone of negative commands (command unit);
            empty = ``deadzones``.
        saturations: per command, the largest magnitude sent (command unit).
        force_caps: per command, ``F_max_i`` in newtons (``inf``: no cap); empty = none.
    """

    rate_hz: float = 20.0
    window: int = 5
    deadzone_mode: DeadzoneMode = "shift"
    positive: tuple[str, ...] = ()
    negative: tuple[str, ...] = ()
    gains: tuple[float, ...] = ()
    gains_negative: tuple[float, ...] = ()
    deadzones: tuple[float, ...] = ()
    deadzones_negative: tuple[float, ...] = ()
    saturations: tuple[float, ...] = ()
    force_caps: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        check_choice("deadzone mode", self.deadzone_mode, DEADZONE_MODES)
        if not 0 < self.rate_hz <= 100:
            raise ConfigError(f"rate_hz must be in (0, 100] Hz, got {self.rate_hz}")
        if self.window < 1:
            raise ConfigError(f"window must be >= 1 step, got {self.window}")
        for name in ("positive", "negative", "gains", "deadzones", "saturations"):
            if len(getattr(self, name)) != N_COMMANDS:
                raise ConfigError(
                    f"{name}: need one entry per command {COMMAND_NAMES}, got {len(getattr(self, name))}"
                )
        _check_optional("force_caps", self.force_caps, lambda c: c > 0, "> 0 N (inf: none)")
        _check_optional("gains_negative", self.gains_negative, lambda g: g >= 0, ">= 0")
        _check_optional("deadzones_negative", self.deadzones_negative, lambda d: d >= 0, ">= 0")
        for slug in self.positive + self.negative:
            class_index(slug)
        for i, n in enumerate(COMMAND_NAMES):
            if self.positive[i] == self.negative[i]:
                raise ConfigError(f"command {n}: positive and negative class are the same")
            if self.gains[i] < 0 or self.deadzones[i] < 0 or self.saturations[i] <= 0:
                raise ConfigError(
                    f"command {n}: need gain >= 0, deadzone >= 0 and saturation > 0, got "
                    f"{self.gains[i]}, {self.deadzones[i]}, {self.saturations[i]}"
                )

    @property
    def steps_per_command(self) -> int:
        """Number of 100 Hz frames between two commands."""
        return max(1, round(100.0 / self.rate_hz))

    @classmethod
    def load(cls, path: str | Path | None = None) -> MappingConfig:
        """Read a mapping file (default: the ``mapping.toml`` shipped with the package).

        Raises:
            ConfigError: the file is missing, not TOML, or a value is invalid.
            UnknownNameError: a command or class name is not known.
        """
        path = DEFAULT_MAPPING_PATH if path is None else Path(path)
        try:
            doc = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"cannot read mapping file {path}: {exc}") from exc
        cmds = doc.get("commands", {})
        for name in cmds:
            if name not in COMMAND_NAMES:
                raise UnknownNameError("command", name, COMMAND_NAMES)
        missing = [n for n in COMMAND_NAMES if n not in cmds]
        if missing:
            raise ConfigError(f"{path}: missing [commands.X] tables for {missing}")
        rows = [cmds[n] for n in COMMAND_NAMES]
        need = ("positive", "negative", "gain", "saturation")
        for n, r in zip(COMMAND_NAMES, rows, strict=True):
            lacking = [k for k in need if k not in r]
            if lacking:
                raise ConfigError(f"{path}: [commands.{n}] needs {need}; missing {lacking}")
        return cls(
            rate_hz=float(doc.get("rate_hz", 20.0)),
            window=int(doc.get("window", 5)),
            deadzone_mode=doc.get("deadzone_mode", "shift"),
            positive=tuple(str(r["positive"]) for r in rows),
            negative=tuple(str(r["negative"]) for r in rows),
            gains=tuple(float(r["gain"]) for r in rows),
            gains_negative=tuple(float(r.get("gain_negative", r["gain"])) for r in rows),
            deadzones=tuple(float(r.get("deadzone", 0.0)) for r in rows),
            deadzones_negative=tuple(
                float(r.get("deadzone_negative", r.get("deadzone", 0.0))) for r in rows
            ),
            saturations=tuple(float(r["saturation"]) for r in rows),
            force_caps=tuple(float(r.get("force_cap", np.inf)) for r in rows),
        )

    @property
    def caps(self) -> np.ndarray:
        """``(8,)`` force caps in newtons (``inf`` where none)."""
        return np.asarray(self.force_caps) if self.force_caps else np.full(N_COMMANDS, np.inf)

    @property
    def negative_gains(self) -> np.ndarray:
        """``(8,)`` gains where the probability difference is negative (``k_i-``)."""
        return np.asarray(self.gains_negative or self.gains)

    @property
    def negative_deadzones(self) -> np.ndarray:
        """``(8,)`` deadzones of negative commands."""
        return np.asarray(self.deadzones_negative or self.deadzones)


def _check_optional(name: str, vals: tuple[float, ...], ok, what: str) -> None:
    """An optional per-command tuple: empty, or one entry per command, each ``ok``."""
    if vals and len(vals) != N_COMMANDS:
        raise ConfigError(
            f"{name}: need one entry per command {COMMAND_NAMES} (or none), got {len(vals)}"
        )
    if any(not ok(v) for v in vals):
        raise ConfigError(f"{name} must be {what}, got {vals}")


def pair_matrix(config: MappingConfig, classes: tuple[str, ...] = CLASS_SLUGS) -> np.ndarray:
    """``(8, n_classes)`` matrix ``D`` with ``D @ p = p(c+) - p(c-)`` per command."""
    d = np.zeros((N_COMMANDS, len(classes)))
    for i in range(N_COMMANDS):
        d[i, class_index(config.positive[i], classes)] += 1.0
        d[i, class_index(config.negative[i], classes)] -= 1.0
    return d


def shape_commands(raw: np.ndarray, config: MappingConfig) -> np.ndarray:
    """Apply the per-command (and per-direction) deadzone and saturation to ``raw`` (..., 8)."""
    raw = np.asarray(raw, dtype=np.float64)
    dz = np.where(raw < 0, config.negative_deadzones, np.asarray(config.deadzones))
    sat = np.asarray(config.saturations)
    mag = np.abs(raw)
    if config.deadzone_mode == "shift":
        mag = np.maximum(mag - dz, 0.0)
    else:
        mag = np.where(mag <= dz, 0.0, mag)
    return np.sign(raw) * np.minimum(mag, sat)


def map_command(
    probs: np.ndarray,
    force_n: float,
    side: Side,
    config: MappingConfig,
    classes: tuple[str, ...] = CLASS_SLUGS,
) -> np.ndarray:
    """The eight commands of one side from (averaged) probabilities and ``|F_t|``.

    Args:
        probs: ``(n_classes,)`` class probabilities (already averaged).
        force_n: pseudo-force magnitude in newtons (>= 0).
        side: the patch, hence the robot side (both sides use the same table; the left
            side's command frame is the mirror image, see :mod:`.frames`).
        config: gains, deadzones, saturations and the class table.
        classes: order of ``probs`` (the classifier's class list).

    Returns:
        ``(8,)`` commands in the order of :data:`COMMAND_NAMES`, in the side's command
        frame (:mod:`.frames`, docs/teleop.md).
    """
    side_index(side)
    probs = np.asarray(probs, dtype=np.float64)
    if probs.shape != (len(classes),):
        raise ShapeError(f"probs: expected ({len(classes)},), got {probs.shape}")
    return _commands(pair_matrix(config, classes) @ probs, force_n, config)


def _commands(diff: np.ndarray, force_n: float, config: MappingConfig) -> np.ndarray:
    """Eq. 9 with the force caps and the per-direction gains, then deadzone and saturation:
    ``(8,)`` commands from the probability differences ``diff`` and ``|F_t|``."""
    force = np.minimum(max(float(force_n), 0.0), config.caps)
    gain = np.where(diff < 0, config.negative_gains, np.asarray(config.gains))
    return shape_commands(gain * force * diff, config)


class Mapper:
    """Stateful mapping for both patches: averages the last ``window`` steps.

    Call :meth:`push` at every 100 Hz tick with both patches' probabilities and forces;
    :meth:`command` returns the ``(2, 8)`` commands from the current window (rows: left,
    right). The owner decides when to call it (every :attr:`MappingConfig.steps_per_command`
    ticks).
    """

    def __init__(
        self, config: MappingConfig | None = None, classes: tuple[str, ...] = CLASS_SLUGS
    ) -> None:
        self.config = config or MappingConfig.load()
        self.classes = tuple(classes)
        self._pairs = pair_matrix(self.config, self.classes)
        self._probs: deque[np.ndarray] = deque(maxlen=self.config.window)
        self._force: deque[np.ndarray] = deque(maxlen=self.config.window)

    def reset(self) -> None:
        """Forget the averaging window."""
        self._probs.clear()
        self._force.clear()

    def push(self, probs: np.ndarray, force_n: np.ndarray) -> None:
        """Add one tick: ``probs`` ``(2, n_classes)``, ``force_n`` ``(2,)`` newtons."""
        probs = np.asarray(probs, dtype=np.float64)
        force_n = np.asarray(force_n, dtype=np.float64)
        if probs.shape != (2, len(self.classes)) or force_n.shape != (2,):
            raise ShapeError(
                f"push: expected probs (2, {len(self.classes)}) and force (2,), got "
                f"{probs.shape} and {force_n.shape}"
            )
        self._probs.append(probs)
        self._force.append(force_n)

    def averaged(self) -> tuple[np.ndarray, np.ndarray]:
        """The window means: probabilities ``(2, n_classes)`` and forces ``(2,)``."""
        if not self._probs:
            p = np.zeros((2, len(self.classes)))
            if NO_TOUCH in self.classes:
                p[:, self.classes.index(NO_TOUCH)] = 1.0
            return p, np.zeros(2)
        return np.mean(self._probs, axis=0), np.mean(self._force, axis=0)

    def command(self) -> np.ndarray:
        """``(2, 8)`` commands (rows left, right) from the current window."""
        probs, force = self.averaged()
        return np.stack(
            [_commands(self._pairs @ probs[row], force[row], self.config) for row in range(2)]
        )
