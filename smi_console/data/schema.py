"""The on-disk layout of a dataset store: file names, SQL schema, schema version.

A store is one directory holding one SQLite database (WAL mode) with the metadata,
labels, tags, soft-delete flags, the undo log *and* the compressed signals, so every
write is one SQLite transaction and a crash can never separate a row from its signals.
See ``docs/store-format.md`` for the full description.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from smi_console.errors import CorruptFileError, StoreError

SCHEMA_VERSION = 2  # bump when the layout changes (and add a MIGRATIONS entry)
FORMAT_NAME = "smi-console-store"
DB_NAME = "store.sqlite"
CREATING_NAME = f".{DB_NAME}.creating"  # a store being created (renamed when complete)
# Files SQLite itself keeps beside the database; anything else in the folder is an orphan.
DB_COMPANIONS: tuple[str, ...] = (DB_NAME, f"{DB_NAME}-wal", f"{DB_NAME}-shm", f"{DB_NAME}-journal")
# 64 KiB pages: a 450 KB signal blob spans 7 pages instead of 110, which made blob
# reads ~10x and commits ~2x faster than the 4 KiB default in a measurement.
PAGE_SIZE = 65536
BUSY_TIMEOUT_S = 30.0  # how long a writer waits for another writer's transaction

DDL: tuple[str, ...] = (
    """CREATE TABLE info (
        key   TEXT PRIMARY KEY,
        value TEXT NOT NULL
    )""",
    """CREATE TABLE trajectories (
        id            INTEGER PRIMARY KEY AUTOINCREMENT,
        label         TEXT    NOT NULL,
        side          TEXT    NOT NULL,
        support       TEXT    NOT NULL,
        operator      TEXT    NOT NULL,
        source        TEXT    NOT NULL,
        seed          TEXT,
        onset_step    INTEGER,
        action_step   INTEGER,
        prior_label   TEXT,
        params        TEXT    NOT NULL,
        created       REAL    NOT NULL,
        deleted       INTEGER NOT NULL DEFAULT 0 CHECK (deleted IN (0, 1)),
        steps         INTEGER NOT NULL CHECK (steps > 0),
        width         INTEGER NOT NULL CHECK (width > 0),
        signal_sha256 TEXT    NOT NULL
    )""",
    """CREATE TABLE signals (
        trajectory_id INTEGER PRIMARY KEY REFERENCES trajectories (id),
        codec         TEXT NOT NULL,
        data          BLOB NOT NULL
    )""",
    """CREATE TABLE tags (
        trajectory_id INTEGER NOT NULL REFERENCES trajectories (id),
        tag           TEXT    NOT NULL,
        UNIQUE (trajectory_id, tag)
    )""",
    """CREATE TABLE undo_log (
        seq           INTEGER PRIMARY KEY AUTOINCREMENT,
        op            TEXT    NOT NULL,
        trajectory_id INTEGER NOT NULL REFERENCES trajectories (id),
        before        TEXT    NOT NULL,
        after         TEXT    NOT NULL,
        at            REAL    NOT NULL,
        undone        INTEGER NOT NULL DEFAULT 0 CHECK (undone IN (0, 1))
    )""",
    "CREATE INDEX trajectories_label ON trajectories (label)",
    "CREATE INDEX tags_tag ON tags (tag)",
)

INFO_KEYS: tuple[str, ...] = ("format", "schema_version", "created", "steps", "width", "codec")

# MIGRATIONS[v]: the statements that take a store from schema version v to v + 1. They
# run inside the first write transaction on an older store, so a store is migrated
# together with that write or not at all; reading never migrates. ADD COLUMN appends
# the column at the end of the table, so code always names its columns.
MIGRATIONS: dict[int, tuple[str, ...]] = {
    1: ("ALTER TABLE trajectories ADD COLUMN action_step INTEGER",),
}
OLDEST_SCHEMA_VERSION = min(MIGRATIONS)  # the oldest layout this code reads and migrates

# SQLite primary result codes that mean "this file is damaged or not a database".
_CORRUPT_CODES = (11, 26)  # SQLITE_CORRUPT, SQLITE_NOTADB
_BUSY_CODES = (5, 6)  # SQLITE_BUSY, SQLITE_LOCKED


def db_path(directory: str | Path) -> Path:
    """The database file of the store in ``directory``."""
    return Path(directory) / DB_NAME


def connect(path: Path, *, readonly: bool) -> sqlite3.Connection:
    """Open the database with the settings every store connection uses.

    ``isolation_level=None`` leaves transactions to the store (explicit ``BEGIN``), and
    ``synchronous=FULL`` makes every commit durable before it returns.
    """
    mode = "ro" if readonly else "rw"
    uri = f"{path.resolve().as_uri()}?mode={mode}"
    try:
        conn = sqlite3.connect(
            uri, uri=True, timeout=BUSY_TIMEOUT_S, isolation_level=None, check_same_thread=False
        )
        conn.execute("PRAGMA foreign_keys = ON")
        conn.execute("PRAGMA synchronous = FULL")
    except sqlite3.Error as exc:
        raise translate(exc, f"opening {path}") from None
    return conn


def translate(exc: sqlite3.Error, what: str) -> StoreError:
    """Turn a sqlite3 error into the project's :class:`StoreError` family."""
    code = (getattr(exc, "sqlite_errorcode", 0) or 0) & 0xFF
    if code in _CORRUPT_CODES or "malformed" in str(exc) or "not a database" in str(exc):
        return CorruptFileError(f"{what}: the database file is corrupt or truncated ({exc})")
    if code in _BUSY_CODES:
        return StoreError(
            f"{what}: the store is locked by another writer for more than {BUSY_TIMEOUT_S:.0f} s"
        )
    return StoreError(f"{what}: {exc}")


def initialise(directory: Path, info: dict[str, str]) -> None:
    """Create the database in ``directory`` so it appears atomically, fully initialised.

    The schema is written to a temporary file, committed, closed (which checkpoints the
    WAL into it), fsynced and renamed into place: a crash leaves either no store or a
    complete empty one, never a half-made database.
    """
    tmp = directory / CREATING_NAME
    tmp.unlink(missing_ok=True)
    conn = sqlite3.connect(tmp, isolation_level=None)
    try:
        conn.execute(f"PRAGMA page_size = {PAGE_SIZE}")
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("BEGIN")
        for stmt in DDL:
            conn.execute(stmt)
        conn.executemany("INSERT INTO info VALUES (?, ?)", info.items())
        conn.execute("COMMIT")
    finally:
        conn.close()
    fsync(tmp)
    os.replace(tmp, db_path(directory))
    fsync(directory)


def stored_version(conn: sqlite3.Connection) -> int:
    """The schema version recorded in the open transaction's snapshot of ``info``."""
    (value,) = conn.execute("SELECT value FROM info WHERE key = 'schema_version'").fetchone()
    return int(value)


def migrate(conn: sqlite3.Connection, version: int) -> None:
    """Bring a store at ``version`` up to :data:`SCHEMA_VERSION` in the caller's transaction."""
    for v in range(version, SCHEMA_VERSION):
        for stmt in MIGRATIONS[v]:
            conn.execute(stmt)
    conn.execute("UPDATE info SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))


def fsync(path: Path) -> None:
    """Flush a file, or a directory entry where the OS allows it, to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some filesystems refuse fsync on directories
        pass
    finally:
        os.close(fd)
