"""One exception hierarchy for the whole project.

Every error the project raises on purpose derives from :class:`SmiError`. Messages say
what was wrong and what is valid, so a user can fix the call without reading the code.
"""

from __future__ import annotations

from collections.abc import Iterable


class SmiError(Exception):
    """Base class of every error raised by SMI Console."""


class ConfigError(SmiError, ValueError):
    """A configuration value is out of range or inconsistent."""


class UnknownNameError(SmiError, KeyError):
    """A name (class slug, patch, support, operator, cell, body, ...) is not known."""

    def __init__(self, kind: str, name: object, valid: Iterable[object]) -> None:
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)
        shown = ", ".join(str(v) for v in self.valid[:40])
        more = "" if len(self.valid) <= 40 else f", ... ({len(self.valid)} in all)"
        super().__init__(f"unknown {kind} {name!r}; valid: {shown}{more}")

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return self.args[0]


class InvalidFrameError(SmiError, ValueError):
    """A skin frame or array has the wrong shape, dtype, range, or contains NaN/inf."""


class ShapeError(InvalidFrameError):
    """An array has the wrong shape."""


class SimulationError(SmiError, RuntimeError):
    """The physics became unstable or a scene could not be built."""


class StoreError(SmiError, RuntimeError):
    """The dataset store rejected an operation; nothing was changed."""


class StateConflictError(StoreError):
    """The request conflicts with the store's current state (a deleted trajectory, a store
    that already exists): HTTP 409."""


class CorruptFileError(StoreError):
    """A file is truncated, corrupt or not what it claims to be."""


class SchemaVersionError(StoreError):
    """A store or file was written by a newer schema version than this code knows."""


class ModelError(SmiError, RuntimeError):
    """A model checkpoint is missing, corrupt, or does not match the data."""


class TrainingError(SmiError, RuntimeError):
    """Training cannot start or continue (empty data, bad labels, ...)."""


class ControlError(SmiError, RuntimeError):
    """The control stack could not produce a safe command."""


class SourceError(SmiError, RuntimeError):
    """A frame source cannot be opened or read (bad address, missing file, busy port)."""


def check_choice(kind: str, value: str, valid: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``valid``, else raise :class:`UnknownNameError`."""
    valid = tuple(valid)
    if value not in valid:
        raise UnknownNameError(kind, value, valid)
    return value
