"""SQL reads and inserts shared by the store's methods (all inside the caller's transaction)."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from smi_console.data.codec import decode, encode, signal_hash
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.records import (
    COLUMN_NAMES,
    RECORD_COLUMNS,
    RECORD_COLUMNS_V1,
    TrajectoryRecord,
    meta_values,
    record_from_row,
)
from smi_console.data.schema import stored_version
from smi_console.errors import CorruptFileError, ShapeError, StoreError, UnknownNameError
from smi_console.skin.frame import FRAME_WIDTH, validate_frames

_INSERT = (
    f"INSERT INTO trajectories ({RECORD_COLUMNS}) VALUES ({', '.join('?' * len(COLUMN_NAMES))})"
)


def select_records(
    conn: sqlite3.Connection, clause: str = "", args: tuple = ()
) -> list[TrajectoryRecord]:
    """Records of the rows matching ``clause`` (e.g. ``"WHERE deleted = 0"``), in id order.

    The version is read in the caller's snapshot, so a store another process migrated
    while this one had it open is read with its new column.
    """
    columns = RECORD_COLUMNS_V1 if stored_version(conn) == 1 else RECORD_COLUMNS
    rows = conn.execute(f"SELECT {columns} FROM trajectories {clause} ORDER BY id", args).fetchall()
    if len(rows) == 1:
        q = conn.execute(
            "SELECT trajectory_id, tag FROM tags WHERE trajectory_id = ? ORDER BY rowid",
            (rows[0][0],),
        )
    else:
        q = conn.execute("SELECT trajectory_id, tag FROM tags ORDER BY rowid")
    tags: dict[int, list[str]] = {}
    for tid, t in q:
        tags.setdefault(tid, []).append(t)
    return [record_from_row(row, tuple(tags.get(row[0], ()))) for row in rows]


def records_by_id(conn: sqlite3.Connection, ids: Iterable[int]) -> list[TrajectoryRecord]:
    """Records of ``ids`` in the given order; every id must exist."""
    wanted = [int(i) for i in ids]
    by_id = {r.id: r for r in select_records(conn)}
    for tid in wanted:
        if tid not in by_id:
            raise unknown_id(conn, tid)
    return [by_id[tid] for tid in wanted]


def unknown_id(conn: sqlite3.Connection, tid: object) -> UnknownNameError:
    """The error for an id that is not in the store, listing the valid ones."""
    ids = [r[0] for r in conn.execute("SELECT id FROM trajectories ORDER BY id")]
    return UnknownNameError("trajectory id", tid, ids)


def read_signals(
    conn: sqlite3.Connection, record: TrajectoryRecord, *, verify: bool, where: str
) -> np.ndarray:
    """Decode the ``(T, 301)`` signals of ``record``, checking the SHA-256 if ``verify``."""
    row = conn.execute(
        "SELECT codec, data FROM signals WHERE trajectory_id = ?", (record.id,)
    ).fetchone()
    what = f"{where} trajectory {record.id}"
    if row is None:
        raise StoreError(f"{what}: signals are missing; run `smi-console dataset check`")
    arr = decode(row[1], row[0], (record.steps, FRAME_WIDTH), what=what)
    if verify and signal_hash(arr) != record.signal_sha256:
        raise CorruptFileError(f"{what}: signals do not match their SHA-256")
    return arr


class Prepared(NamedTuple):
    """A validated, encoded trajectory ready to insert (built outside the transaction)."""

    values: tuple  # meta columns, see :func:`smi_console.data.records.meta_values`
    tags: tuple[str, ...]  # unique, in order
    shape: tuple[int, int]  # (T, 301)
    sha256: str  # signal hash
    codec: str  # how ``blob`` is encoded
    blob: bytes  # encoded signals


def prepare(
    index: int, signals: np.ndarray, meta: TrajectoryMeta, steps: int | None, codec: str
) -> Prepared:
    """Validate and encode one trajectory before any write starts.

    Encoding here, not inside the transaction, keeps the write lock short.

    Raises:
        ShapeError: signals are not ``(steps, 301)`` (``(T, 301)`` if ``steps`` is None).
        InvalidFrameError: NaN/inf or values outside [0, 1].
        StoreError: invalid metadata (operator, seed, params, tags).
    """
    values = meta_values(meta)
    arr = validate_frames(signals, name=f"trajectory {index} signals")
    if arr.ndim != 2 or arr.shape[0] < 1 or (steps is not None and arr.shape[0] != steps):
        want = f"({steps}, {FRAME_WIDTH})" if steps else f"(T, {FRAME_WIDTH})"
        raise ShapeError(f"trajectory {index} signals: expected shape {want}, got {arr.shape}")
    arr = np.ascontiguousarray(arr)
    return Prepared(
        values,
        tuple(dict.fromkeys(meta.tags)),
        (int(arr.shape[0]), int(arr.shape[1])),
        signal_hash(arr),
        codec,
        encode(arr, codec),  # type: ignore[arg-type]
    )


def insert(
    conn: sqlite3.Connection, row: Prepared, *, tid: int | None = None, deleted: bool = False
) -> int:
    """Insert one prepared trajectory (row, signals, tags); returns its id."""
    cur = conn.execute(_INSERT, (tid, *row.values, int(deleted), *row.shape, row.sha256))
    new_id = int(cur.lastrowid)
    conn.execute("INSERT INTO signals VALUES (?, ?, ?)", (new_id, row.codec, row.blob))
    conn.executemany("INSERT INTO tags VALUES (?, ?)", [(new_id, t) for t in row.tags])
    return new_id
