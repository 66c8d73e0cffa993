"""Value types the store hands out, and their conversion to and from table rows."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from smi_console.data.meta import TrajectoryMeta
from smi_console.errors import StoreError

# Columns of ``trajectories`` in the order :func:`record_from_row` reads them (and
# :func:`meta_values` gives label..created).
COLUMN_NAMES = (
    "id", "label", "side", "support", "operator", "source", "seed", "onset_step",
    "action_step", "prior_label", "params", "created", "deleted", "steps", "width",
    "signal_sha256",
)  # fmt: skip
RECORD_COLUMNS = ", ".join(COLUMN_NAMES)
# The same for a schema v1 store, which has no action_step column: it reads as NULL.
RECORD_COLUMNS_V1 = ", ".join(
    "NULL AS action_step" if c == "action_step" else c for c in COLUMN_NAMES
)


@dataclass(frozen=True)
class TrajectoryRecord:
    """One stored trajectory's metadata, without its signals.

    Attributes:
        id: the store's id of the trajectory (stable; never reused).
        meta: label, side, support, operator, source, seed, tags, params, creation time.
        deleted: soft-deleted (kept on disk, hidden unless asked for).
        steps: number of time steps T of its ``(T, 301)`` signals.
        signal_sha256: SHA-256 of the signals (see :func:`smi_console.data.codec.signal_hash`).
    """

    id: int
    meta: TrajectoryMeta
    deleted: bool = False
    steps: int = 0
    signal_sha256: str = ""

    @property
    def label(self) -> str:
        """Class slug of the trajectory."""
        return self.meta.label

    @property
    def side(self) -> str:
        """Patch side it was measured on."""
        return self.meta.side


class Trajectory(NamedTuple):
    """What :meth:`Store.get` returns: the ``(T, 301)`` float32 signals and the record."""

    signals: np.ndarray
    record: TrajectoryRecord


class Arrays(NamedTuple):
    """What :meth:`Store.arrays` returns: ``X (N, T, 301)``, ``y (N,)`` and the records."""

    X: np.ndarray
    y: np.ndarray
    records: list[TrajectoryRecord]


class Edit(NamedTuple):
    """One entry of the undo log (what :meth:`Store.undo` undid)."""

    seq: int
    op: str
    trajectory_id: int
    before: dict[str, Any]
    after: dict[str, Any]


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, set, frozenset)):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


def params_json(params: dict[str, Any]) -> str:
    """Serialise generator params to canonical JSON; numpy scalars/arrays become numbers/lists."""
    try:
        return json.dumps(params, sort_keys=True, allow_nan=False, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise StoreError(
            f"meta.params must be JSON-serialisable (numbers, strings, lists, dicts; finite): {exc}"
        ) from None


def meta_values(meta: TrajectoryMeta) -> tuple[Any, ...]:
    """Validate the parts of ``meta`` TrajectoryMeta does not check, and return row values.

    Order: label, side, support, operator, source, seed, onset_step, action_step,
    prior_label, params, created.
    """
    if not isinstance(meta, TrajectoryMeta):
        raise StoreError(f"meta must be a TrajectoryMeta, got {type(meta).__name__}")
    if not isinstance(meta.operator, str) or not meta.operator.strip():
        raise StoreError(f"meta.operator must be a non-empty string, got {meta.operator!r}")
    seed = meta.seed
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise StoreError(f"meta.seed must be an integer or None, got {seed!r}")
        seed = str(int(seed))
    onset = _step_index("onset_step", meta.onset_step)
    action = _step_index("action_step", meta.action_step)
    created = float(meta.created)
    if not math.isfinite(created):
        raise StoreError(f"meta.created must be a finite time, got {meta.created!r}")
    for t in meta.tags:
        check_tag(t)
    return (
        meta.label,
        meta.side,
        meta.support,
        meta.operator,
        meta.source,
        seed,
        onset,
        action,
        meta.prior_label,
        params_json(meta.params),
        created,
    )


def _step_index(name: str, value: object) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise StoreError(f"meta.{name} must be a step index >= 0 or None, got {value!r}")
    return int(value)


def check_tag(tag: object) -> str:
    """A tag is a non-empty string without commas or surrounding whitespace."""
    if not isinstance(tag, str) or not tag or tag != tag.strip() or "," in tag:
        raise StoreError(
            f"invalid tag {tag!r}: tags are non-empty strings without commas or "
            "leading/trailing whitespace"
        )
    return tag


def record_from_row(row: tuple[Any, ...], tags: tuple[str, ...]) -> TrajectoryRecord:
    """Build a record from a row selected with :data:`RECORD_COLUMNS` (or ``_V1``)."""
    (tid, label, side, support, operator, source, seed, onset, action, prior, params,
     created, deleted, steps, _width, sha) = row  # fmt: skip
    meta = TrajectoryMeta(
        label=label,
        side=side,
        support=support,
        operator=operator,
        source=source,
        seed=None if seed is None else int(seed),
        onset_step=onset,
        action_step=action,
        prior_label=prior,
        tags=tags,
        params=json.loads(params),
        created=created,
    )
    return TrajectoryRecord(
        id=int(tid), meta=meta, deleted=bool(deleted), steps=int(steps), signal_sha256=sha
    )
