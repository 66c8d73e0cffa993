"""Integrity check of a store: what ``smi-console dataset check`` runs."""

from __future__ import annotations

import json
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.data.codec import decode, signal_hash
from smi_console.data.meta import PATCH_SIDES, SOURCES, SUPPORTS
from smi_console.data.schema import DB_COMPANIONS, OLDEST_SCHEMA_VERSION, SCHEMA_VERSION
from smi_console.errors import SmiError

_MAX_LISTED = 50  # problems listed in full; the rest are counted


@dataclass(frozen=True)
class CheckReport:
    """Result of :meth:`Store.check`.

    Attributes:
        ok: no problem found.
        schema_version: the store's schema version (an older one is migrated by the
            store's next write).
        n_trajectories: rows in the store, deleted ones included.
        n_deleted: soft-deleted rows.
        n_signals_verified: signal blobs decoded and matched against their SHA-256.
        problems: one line per problem found (at most 50, then a count).
        seconds: how long the check took.
    """

    ok: bool
    schema_version: int
    n_trajectories: int
    n_deleted: int
    n_signals_verified: int
    problems: tuple[str, ...]
    seconds: float

    def __str__(self) -> str:
        head = "ok" if self.ok else f"{len(self.problems)} problem(s)"
        version = f"schema v{self.schema_version}"
        if OLDEST_SCHEMA_VERSION <= self.schema_version < SCHEMA_VERSION:
            version += f" (becomes v{SCHEMA_VERSION} on the next write)"
        lines = [
            f"{head}: {version}, {self.n_trajectories} trajectories "
            f"({self.n_deleted} deleted), {self.n_signals_verified} signal blobs verified "
            f"in {self.seconds:.2f} s"
        ]
        return "\n".join(lines + [f"  - {p}" for p in self.problems])


def check_store(conn: sqlite3.Connection, directory: Path) -> CheckReport:
    """Run every check on an open store connection; never raises for damage it finds."""
    t0 = time.perf_counter()
    problems: list[str] = []
    n_rows = n_deleted = n_ok = 0
    version = -1
    try:
        conn.execute("BEGIN")
        try:
            version = _check_structure(conn, problems)
            n_rows, n_deleted = conn.execute(
                "SELECT COUNT(*), COALESCE(SUM(deleted), 0) FROM trajectories"
            ).fetchone()
            _check_rows(conn, problems, version)
            n_ok = _check_signals(conn, problems)
        finally:
            conn.execute("COMMIT")
    except sqlite3.Error as exc:
        problems.append(f"database error while checking: {exc}")
    problems.extend(_check_files(directory))
    if len(problems) > _MAX_LISTED:
        problems = [*problems[:_MAX_LISTED], f"... and {len(problems) - _MAX_LISTED} more"]
    return CheckReport(
        ok=not problems,
        schema_version=version,
        n_trajectories=int(n_rows),
        n_deleted=int(n_deleted),
        n_signals_verified=n_ok,
        problems=tuple(problems),
        seconds=time.perf_counter() - t0,
    )


def _check_structure(conn: sqlite3.Connection, problems: list[str]) -> int:
    lines = [r[0] for r in conn.execute("PRAGMA integrity_check")]
    if lines != ["ok"]:
        problems.extend(f"sqlite integrity: {line}" for line in lines[:10])
    problems.extend(
        f"orphan row in {table} (rowid {rowid}) pointing at missing {parent}"
        for table, rowid, parent, _ in conn.execute("PRAGMA foreign_key_check")
    )
    info = dict(conn.execute("SELECT key, value FROM info"))
    version = int(info.get("schema_version", -1))
    if not OLDEST_SCHEMA_VERSION <= version <= SCHEMA_VERSION:
        problems.append(
            f"schema version {version}, expected {OLDEST_SCHEMA_VERSION} to {SCHEMA_VERSION}"
        )
    return version


def _check_rows(conn: sqlite3.Connection, problems: list[str], version: int) -> None:
    domains = {"label": CLASS_SLUGS, "side": PATCH_SIDES, "support": SUPPORTS, "source": SOURCES}
    for column, valid in domains.items():
        for tid, value in conn.execute(f"SELECT id, {column} FROM trajectories"):
            if value not in valid:
                problems.append(f"trajectory {tid}: invalid {column} {value!r}")
    for tid, prior in conn.execute("SELECT id, prior_label FROM trajectories"):
        if prior is not None and prior not in CLASS_SLUGS:
            problems.append(f"trajectory {tid}: invalid prior_label {prior!r}")
    for column in ("onset_step", "action_step") if version >= 2 else ("onset_step",):
        q = conn.execute(
            f"SELECT id, {column} FROM trajectories WHERE {column} IS NOT NULL "
            f"AND (typeof({column}) != 'integer' OR {column} < 0)"
        )
        problems.extend(f"trajectory {t}: invalid {column} {v!r}" for t, v in q)
    for tid, params in conn.execute("SELECT id, params FROM trajectories"):
        try:
            json.loads(params)
        except (TypeError, ValueError):
            problems.append(f"trajectory {tid}: params are not valid JSON")
    info = dict(conn.execute("SELECT key, value FROM info"))
    if info.get("steps"):
        q = conn.execute(
            "SELECT id, steps FROM trajectories WHERE steps != ?", (int(info["steps"]),)
        )
        problems.extend(f"trajectory {t}: {s} steps, store requires {info['steps']}" for t, s in q)
    q = conn.execute(
        "SELECT t.id FROM trajectories t LEFT JOIN signals s ON s.trajectory_id = t.id "
        "WHERE s.trajectory_id IS NULL"
    )
    problems.extend(f"trajectory {tid}: signals are missing" for (tid,) in q)


def _check_signals(conn: sqlite3.Connection, problems: list[str]) -> int:
    verified = 0
    q = conn.execute(
        "SELECT t.id, t.steps, t.width, t.signal_sha256, s.codec, s.data "
        "FROM signals s JOIN trajectories t ON t.id = s.trajectory_id"
    )
    for tid, steps, width, sha, codec, blob in q:
        try:
            arr = decode(blob, codec, (steps, width), what=f"trajectory {tid}")
        except SmiError as exc:
            problems.append(str(exc))
            continue
        if signal_hash(arr) != sha:
            problems.append(f"trajectory {tid}: signals do not match their SHA-256")
            continue
        if not np.all(np.isfinite(arr)) or arr.min() < 0.0 or arr.max() > 1.0:
            problems.append(f"trajectory {tid}: signals are not finite values in [0, 1]")
            continue
        verified += 1
    return verified


def _check_files(directory: Path) -> list[str]:
    return [
        f"unexpected file in the store directory: {p.name}"
        for p in sorted(directory.iterdir())
        if p.name not in DB_COMPANIONS
    ]
