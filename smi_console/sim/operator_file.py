"""Operator profiles as TOML files: a lab describes its own operators without editing the
package.

A file holds one :class:`~smi_console.sim.operators.Operator`: its top-level keys are the
operator's fields, the table ``[hand]`` its :class:`~smi_console.sim.hand.HandProfile` and
the table ``[off_hand]`` its :class:`~smi_console.sim.operators.OffHand`. Keys are the
field names; values are plain numbers in SI units, arrays of them, or strings (``name``,
``dominant``). The unit, range and meaning of every key are in :data:`OPERATOR_FIELDS`,
:data:`HAND_FIELDS` and :data:`OFF_HAND_FIELDS` (and docs/operators.md). A missing key
takes the dataclass default. ``name`` defaults to the file's stem and must not be a
built-in operator's: the dataset stores the name with each trajectory, so a name must
mean one profile. Every error is one line: the file, the key, what is wrong, what is valid.

:func:`operator_to_toml` writes a profile back (every field, each with its unit), so a
built-in operator is a template: ``operator_to_toml(get_operator("alice"))``.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from smi_console.errors import ConfigError, SmiError
from smi_console.sim.hand import HandProfile
from smi_console.sim.operators import OPERATORS, OffHand, Operator

SUFFIX = ".toml"
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,39}")
RESERVED_NAMES = ("default",)  # an injection's "default" means the first built-in operator
SIDES = ("left", "right")

Kind = Literal["number", "pair", "four"]
_COUNT = {"number": 1, "pair": 2, "four": 4}


@dataclass(frozen=True)
class FieldSpec:
    """One numeric key of an operator file: its shape, unit and valid range.

    Attributes:
        kind: ``"number"``, ``"pair"`` (an array of two numbers) or ``"four"`` (four).
        unit: SI unit of the value (``""``: a ratio or a factor, no unit).
        low: lowest valid value (of every element of an array).
        high: highest valid value.
        low_open: ``low`` itself is not valid (the value must be greater).
        about: what the value is (the comment :func:`operator_to_toml` writes).
        source: where the range comes from; ``""`` = an assumption (docs/operators.md).
    """

    kind: Kind
    unit: str
    low: float
    high: float
    low_open: bool = False
    about: str = ""
    source: str = ""

    def interval(self) -> str:
        """The valid range in interval notation with its unit, e.g. ``(0, 40] N``."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}]{unit}"

    def describe(self) -> str:
        """The shape and range, e.g. ``a number in (0, 40] N``."""
        shape = "a number" if self.kind == "number" else f"an array of {_COUNT[self.kind]} numbers"
        return f"{shape} in {self.interval()}"

    def contains(self, x: float) -> bool:
        """Whether ``x`` lies in the valid range (NaN and infinities never do)."""
        above = x > self.low if self.low_open else x >= self.low
        return math.isfinite(x) and above and x <= self.high


def _f(kind: Kind, unit: str, low: float, high: float, about: str, **kw: Any) -> FieldSpec:
    return FieldSpec(kind, unit, low, high, about=about, **kw)


# Meanings and sources from the docstrings of sim/operators.py and sim/hand.py. A bound
# without a source is an assumption (a sane human range); docs/operators.md says why.
OPERATOR_FIELDS: dict[str, FieldSpec] = {
    "force": _f("number", "N", 0.0, 40.0, "mean pressing force", low_open=True),
    "force_spread": _f("number", "", 0.0, 1.0, "log-normal spread of the force between trials"),
    "speed": _f("number", "", 0.5, 2.0, "mean speed factor, > 1 is faster than nominal"),
    "onset": _f("pair", "s", 0.0, 3.0, "[min, max] time the prior motion runs, trick 2"),
    "offset": _f("pair", "m", -0.02, 0.02, "habitual placement on the patch, canonical x, y"),
    "placement_spread": _f("number", "m", 0.0, 0.015, "trial-to-trial placement scatter per axis"),
    "yaw": _f("number", "rad", -0.35, 0.35, "habitual rotation about the patch normal"),
    "amplitude": _f("number", "", 0.5, 2.0, "habitual size of shear, tilt and twist, 1 = nominal"),
    "tremor_g": _f("number", "g", 0.0015, 0.035, "peak acceleration of physiological tremor",
                   source="Wade, Gresty & Findley 1982"),
    "tremor_hz": _f("number", "Hz", 4.0, 12.0, "dominant tremor frequency, about 7 Hz"),
}  # fmt: skip
HAND_FIELDS: dict[str, FieldSpec] = {
    "palm_length": _f("number", "m", 0.0, 0.15, "wrist crease to finger roots", low_open=True),
    "palm_width": _f("number", "m", 0.0, 0.13, "across the knuckles", low_open=True),
    "palm_thickness": _f("number", "m", 0.0, 0.05, "palm capsule diameter", low_open=True),
    "finger_lengths": _f("four", "m", 0.0, 0.12, "index, middle, ring, little", low_open=True),
    "thumb_length": _f("number", "m", 0.0, 0.10, "thumb root to tip", low_open=True),
    "finger_radius": _f("number", "m", 0.0, 0.015, "radius of the proximal finger segments",
                        low_open=True),
    "palm_mass": _f("number", "kg", 0.0, 1.5, "palm mass; the hand weighs about palm + 0.2 kg",
                    low_open=True),
    "finger_kp": _f("number", "N m/rad", 0.0, 10.0, "finger joint servo stiffness: sets the "
                    "pinch force", low_open=True),
    "weld_timeconst": _f("number", "s", 0.005, 0.2, "soft weld time constant: how stiffly the "
                         "arm follows"),
}  # fmt: skip
OFF_HAND_FIELDS: dict[str, FieldSpec] = {
    "force": _f("number", "", 0.5, 1.5, "force ratio; 0.9: the dominant grip is 10 % "
                "stronger, Petersen et al. 1989"),
    "speed": _f("number", "", 0.5, 1.5, "speed factor ratio"),
    "spread": _f("number", "", 0.5, 3.0, "placement scatter ratio"),
    "offset": _f("pair", "m", -0.02, 0.02, "habitual placement relative to the mirror image"),
    "yaw": _f("number", "rad", -0.35, 0.35, "habitual rotation relative to the mirror image"),
}  # fmt: skip
TABLES: tuple[str, ...] = ("hand", "off_hand")
TOP_KEYS: tuple[str, ...] = ("name", *OPERATOR_FIELDS, "dominant", *TABLES)


def is_operator_file(spec: str) -> bool:
    """Whether an operator spec names a file (it ends in ``.toml``) rather than a profile."""
    return spec.lower().endswith(SUFFIX)


def _type_name(value: object) -> str:
    """How a TOML value's type reads in an error message."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, int | float):
        return "a number"
    return f"a {type(value).__name__}"  # TOML dates and times


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _number(value: object) -> float | None:
    """A TOML integer or float as a float; ``None`` for anything else (booleans too)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value)


def _check(where: str, key: str, value: object, spec: FieldSpec) -> float | tuple[float, ...]:
    """``value`` as a float (or tuple of floats) in range, else a one-line ConfigError."""
    if spec.kind == "number":
        nums = [_number(value)]
    elif isinstance(value, list) and len(value) == _COUNT[spec.kind]:
        nums = [_number(v) for v in value]
    else:
        nums = [None]
    if any(x is None for x in nums):
        raise ConfigError(
            f"{where}: {key} must be {spec.describe()} ({spec.about}), got {_shown(value)} "
            f"({_type_name(value)})"
        )
    if not all(spec.contains(x) for x in nums):  # type: ignore[arg-type]
        cited = f" ({spec.source})" if spec.source else ""
        raise ConfigError(
            f"{where}: {key} = {_shown(value)} is out of range; give a value in "
            f"{spec.interval()}{cited}"
        )
    return nums[0] if spec.kind == "number" else tuple(nums)  # type: ignore[return-value]


def _table(
    where: str, table: Mapping[str, Any], specs: Mapping[str, FieldSpec], section: str
) -> dict[str, Any]:
    """The checked values of one table (``section``: ``"hand"``, ``"off_hand"``)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key not in specs:
            raise ConfigError(
                f"{where}: unknown field {key!r} in [{section}]; valid: {', '.join(specs)}"
            )
        out[key] = _check(where, f"{section}.{key}", value, specs[key])
    return out


def _subtable(where: str, doc: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(
            f"{where}: {key} must be a table ([{key}] and its keys below it), got "
            f"{_shown(value)} ({_type_name(value)})"
        )
    return value


def _unknown_top(where: str, key: str) -> ConfigError:
    hint = f" ({key} belongs in the [hand] table)" if key in HAND_FIELDS else ""
    valid = ", ".join(k for k in TOP_KEYS if k not in TABLES)
    return ConfigError(
        f"{where}: unknown field {key!r} at the top level{hint}; valid: {valid}, "
        "and the tables [hand] and [off_hand]"
    )


def check_name(where: str, name: object) -> str:
    """A valid operator name: 1-40 letters, digits, ``_`` or ``-``, and not reserved."""
    if not isinstance(name, str):
        raise ConfigError(
            f'{where}: name must be a string such as "erin", got {_shown(name)} '
            f"({_type_name(name)})"
        )
    if not NAME_PATTERN.fullmatch(name):
        raise ConfigError(
            f"{where}: name {name!r} is not valid; use 1-40 letters, digits, '_' or '-', "
            'starting with a letter or digit (set name = "..." in the file)'
        )
    if name.casefold() in RESERVED_NAMES:
        raise ConfigError(f"{where}: name {name!r} is reserved; give the operator another name")
    return name


def operator_from_toml(
    text: str, *, default_name: str | None = None, source: str = "operator TOML"
) -> Operator:
    """Parse and validate one operator profile from TOML text.

    Args:
        text: the TOML document.
        default_name: the name when the document has no ``name`` key (a file's stem).
        source: how errors name the document (a file's path).

    Raises:
        ConfigError: malformed TOML, an unknown key, a wrong type, a value out of range,
            a bad name; one line that names ``source`` and the key.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    for key in doc:
        if key not in TOP_KEYS:
            raise _unknown_top(source, key)
    if "name" not in doc and default_name is None:
        raise ConfigError(f'{source}: the profile has no name; add name = "..."')
    name = check_name(source, doc.get("name", default_name))
    dominant = doc.get("dominant", "right")
    if dominant not in SIDES:
        raise ConfigError(f'{source}: dominant must be "left" or "right", got {_shown(dominant)}')
    top = {k: v for k, v in doc.items() if k in OPERATOR_FIELDS}
    values = {k: _check(source, k, v, OPERATOR_FIELDS[k]) for k, v in top.items()}
    onset = values.get("onset", Operator.onset)
    if onset[0] > onset[1]:
        raise ConfigError(f"{source}: onset = {list(onset)} must be [min, max] with min <= max (s)")
    hand = _table(source, _subtable(source, doc, "hand"), HAND_FIELDS, "hand")
    radius = hand.get("finger_radius", HandProfile.finger_radius)
    width = hand.get("palm_width", HandProfile.palm_width)
    if radius > width / 8:
        raise ConfigError(
            f"{source}: hand.finger_radius = {radius:g} m is too thick for hand.palm_width = "
            f"{width:g} m; four fingers side by side need finger_radius <= palm_width / 8"
        )
    off = _table(source, _subtable(source, doc, "off_hand"), OFF_HAND_FIELDS, "off_hand")
    try:
        return Operator(
            name, hand=HandProfile(**hand), dominant=dominant, off_hand=OffHand(**off), **values
        )
    except SmiError as exc:  # the dataclasses' own checks, should the tables miss one
        raise ConfigError(f"{source}: {exc}") from None


# Files already read, by (resolved path, modification time, size): the dataset generator
# asks for the profile of every job; an edited file is read again.
_LOADED: dict[tuple[str, int, int], Operator] = {}


def load_operator_file(path: str | os.PathLike[str]) -> Operator:
    """Read an operator profile from a ``.toml`` file (format: docs/operators.md).

    Raises:
        ConfigError: the file is missing or unreadable, not TOML, invalid (see
            :func:`operator_from_toml`), or its name is a built-in operator's.
    """
    p = Path(path)
    where = f"operator file {p}"
    try:
        st = p.stat()
        key = (str(p.resolve()), st.st_mtime_ns, st.st_size)
        if key in _LOADED:
            return _LOADED[key]
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(
            f"{where} not found; give a built-in operator ({', '.join(OPERATORS)}) or the "
            "path of an existing .toml file"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {where}: {exc}") from None
    op = operator_from_toml(text, default_name=p.stem, source=where)
    clash = next((b for b in OPERATORS if b.casefold() == op.name.casefold()), None)
    if clash is not None:
        raise ConfigError(
            f"{where}: the name {op.name!r} is taken by the built-in operator {clash!r}; the "
            'dataset stores operators by name, so set name = "..." to a name of its own'
        )
    _LOADED[key] = op
    return op


def _value(x: float | tuple[float, ...]) -> str:
    if isinstance(x, tuple):
        return "[" + ", ".join(repr(float(v)) for v in x) + "]"
    return repr(float(x))


def _lines(obj: object, specs: Mapping[str, FieldSpec]) -> list[str]:
    out = []
    for key, spec in specs.items():
        unit = f"{spec.unit}: " if spec.unit else ""
        out.append(f"{key} = {_value(getattr(obj, key))}  # {unit}{spec.about}")
    return out


def operator_to_toml(op: Operator) -> str:
    """The profile as an operator file (every field, each with its unit in a comment);
    :func:`operator_from_toml` reads it back to an equal :class:`Operator`."""
    lines = [
        f"# Operator profile {op.name!r} (smi-console; every key: docs/operators.md)",
        f'name = "{op.name}"  # stored with each trajectory; a file may not take a built-in name',
        *_lines(op, OPERATOR_FIELDS),
        f'dominant = "{op.dominant}"  # the hand the person favours: "left" or "right"',
        "",
        "[hand]  # the hand's sizes and gains",
        *_lines(op.hand, HAND_FIELDS),
        "",
        "[off_hand]  # how the other hand differs from the dominant one",
        *_lines(op.off_hand, OFF_HAND_FIELDS),
    ]
    return "\n".join(lines) + "\n"
