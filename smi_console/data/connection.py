"""The connection half of a store: opening checks, transactions, error translation.

:class:`StoreConnection` is the base of :class:`smi_console.data.store.Store`; it owns
the SQLite connection and hands out read and write transactions, serialised by a lock
so one store object can be shared by threads. A store of an older schema version is
read as it is and migrated by its first write transaction (see ``schema.MIGRATIONS``).
"""

from __future__ import annotations

import contextlib
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Self

from smi_console.data.schema import (
    FORMAT_NAME,
    INFO_KEYS,
    OLDEST_SCHEMA_VERSION,
    SCHEMA_VERSION,
    migrate,
    stored_version,
    translate,
)
from smi_console.errors import CorruptFileError, SchemaVersionError, StoreError


class StoreConnection:
    """An open store database; see :class:`~smi_console.data.store.Store` for the API."""

    def __init__(self, path: Path, conn: sqlite3.Connection, *, readonly: bool) -> None:
        self._path = path
        self._conn: sqlite3.Connection | None = conn
        self._readonly = readonly
        self._lock = threading.RLock()
        try:
            self._info = self._validate_info(path)
        except BaseException:
            conn.close()
            raise

    def _validate_info(self, path: Path) -> dict[str, str]:
        info = dict(self._sql("SELECT key, value FROM info", what="reading store info"))
        missing = [k for k in INFO_KEYS if k not in info]
        if info.get("format") != FORMAT_NAME or missing:
            raise StoreError(f"{path} is not an {FORMAT_NAME} (missing info: {missing})")
        try:
            version = int(info["schema_version"])
        except ValueError:
            raise CorruptFileError(
                f"{path}: schema version {info['schema_version']!r} is not a number"
            ) from None
        _check_version(path, version)
        return info

    def close(self) -> None:
        """Close the database (idempotent)."""
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Store({str(self._path)!r}, readonly={self._readonly})"

    @property
    def path(self) -> Path:
        """The dataset directory."""
        return self._path

    @property
    def readonly(self) -> bool:
        """Whether writes are refused."""
        return self._readonly

    @property
    def schema_version(self) -> int:
        """The store's schema version when opened, or :data:`SCHEMA_VERSION` once written."""
        return int(self._info["schema_version"])

    @property
    def steps(self) -> int | None:
        """Required trajectory length T, or ``None`` if any length is accepted."""
        return int(self._info["steps"]) if self._info["steps"] else None

    @property
    def codec(self) -> str:
        """Codec used for new signals."""
        return self._info["codec"]

    def _connection(self) -> sqlite3.Connection:
        if self._conn is None:
            raise StoreError(f"{self!r} is closed")
        return self._conn

    def _sql(self, query: str, args: tuple = (), *, what: str = "querying") -> list[tuple]:
        with self._lock:
            try:
                return self._connection().execute(query, args).fetchall()
            except sqlite3.Error as exc:
                raise translate(exc, f"{what} {self._path}") from None

    @contextlib.contextmanager
    def _read(self, what: str) -> Iterator[sqlite3.Connection]:
        """One read transaction: a consistent snapshot even while another process writes."""
        with self._lock:
            conn = self._connection()
            try:
                conn.execute("BEGIN")
                try:
                    yield conn
                finally:
                    conn.execute("COMMIT")
            except sqlite3.Error as exc:
                raise translate(exc, f"{what} {self._path}") from None

    @contextlib.contextmanager
    def _write(self, what: str) -> Iterator[sqlite3.Connection]:
        """One write transaction: committed entirely, or rolled back on any error."""
        if self._readonly:
            raise StoreError(f"{what}: {self._path} was opened read-only")
        with self._lock:
            conn = self._connection()
            try:
                conn.execute("BEGIN IMMEDIATE")
                try:
                    upgraded = self._migrate(conn)
                    yield conn
                except BaseException:
                    if conn.in_transaction:
                        conn.execute("ROLLBACK")
                    raise
                conn.execute("COMMIT")
                if upgraded:
                    self._info["schema_version"] = str(SCHEMA_VERSION)
            except sqlite3.Error as exc:
                if conn.in_transaction:
                    conn.execute("ROLLBACK")
                raise translate(exc, f"{what} {self._path}") from None

    def _migrate(self, conn: sqlite3.Connection) -> bool:
        """Migrate an older store inside the write transaction; ``True`` if it was older."""
        if self.schema_version == SCHEMA_VERSION:
            return False
        version = stored_version(conn)  # another process may have migrated it since opening
        _check_version(self._path, version)
        if version < SCHEMA_VERSION:
            migrate(conn, version)
        return True


def _check_version(path: Path, version: int) -> None:
    if not OLDEST_SCHEMA_VERSION <= version <= SCHEMA_VERSION:
        newer = version > SCHEMA_VERSION
        raise SchemaVersionError(
            f"{path} has schema version {version} ({'newer' if newer else 'older'}); "
            f"this smi-console reads versions {OLDEST_SCHEMA_VERSION} to {SCHEMA_VERSION}"
            + (": upgrade smi-console" if newer else "")
        )
