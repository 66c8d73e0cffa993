"""Relabel, tag, untag, soft-delete and their undo log, each inside the caller's transaction.

Every edit writes one ``undo_log`` row with the state before and after it; :func:`undo`
takes the newest row not yet undone, puts the ``before`` state back and marks it undone,
so repeated undos walk back through history. A no-op edit (relabelling to the same
label, re-adding a present tag) is logged too, so "undo" always undoes the user's last
action.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Sequence
from typing import Any

from smi_console.data.records import Edit, check_tag
from smi_console.errors import StateConflictError, StoreError, UnknownNameError


def _row(conn: sqlite3.Connection, tid: int) -> tuple[str, int]:
    row = conn.execute("SELECT label, deleted FROM trajectories WHERE id = ?", (int(tid),))
    found = row.fetchone()
    if found is None:
        ids = [r[0] for r in conn.execute("SELECT id FROM trajectories ORDER BY id")]
        raise UnknownNameError("trajectory id", tid, ids)
    return found[0], int(found[1])


def _tags(conn: sqlite3.Connection, tid: int) -> list[str]:
    q = conn.execute("SELECT tag FROM tags WHERE trajectory_id = ? ORDER BY rowid", (tid,))
    return [t for (t,) in q]


def _log(
    conn: sqlite3.Connection, op: str, tid: int, before: dict[str, Any], after: dict[str, Any]
) -> None:
    conn.execute(
        "INSERT INTO undo_log (op, trajectory_id, before, after, at) VALUES (?, ?, ?, ?, ?)",
        (op, int(tid), json.dumps(before), json.dumps(after), time.time()),
    )


def _require_live(tid: int, deleted: int, what: str) -> None:
    if deleted:
        raise StateConflictError(
            f"cannot {what} trajectory {tid}: it is deleted (undo or restore first)"
        )


def relabel(conn: sqlite3.Connection, tid: int, label: str) -> None:
    """Set the label of ``tid`` (label already validated)."""
    old, deleted = _row(conn, tid)
    _require_live(tid, deleted, "relabel")
    conn.execute("UPDATE trajectories SET label = ? WHERE id = ?", (label, int(tid)))
    _log(conn, "relabel", tid, {"label": old}, {"label": label})


def tag(conn: sqlite3.Connection, tid: int, tags: Sequence[str]) -> None:
    """Add the tags ``tid`` does not have yet."""
    _, deleted = _row(conn, tid)
    _require_live(tid, deleted, "tag")
    if not tags:
        raise StoreError("tag: give at least one tag")
    present = set(_tags(conn, tid))
    added = [t for t in dict.fromkeys(check_tag(t) for t in tags) if t not in present]
    conn.executemany("INSERT INTO tags VALUES (?, ?)", [(int(tid), t) for t in added])
    _log(conn, "tag", tid, {"tags": []}, {"tags": added})


def untag(conn: sqlite3.Connection, tid: int, tags: Sequence[str]) -> None:
    """Remove tags from ``tid``; every one must be present."""
    _, deleted = _row(conn, tid)
    _require_live(tid, deleted, "untag")
    if not tags:
        raise StoreError("untag: give at least one tag")
    present = _tags(conn, tid)
    removed = list(dict.fromkeys(tags))
    for t in removed:
        if t not in present:
            raise UnknownNameError(f"tag of trajectory {tid}", t, present)
    conn.executemany(
        "DELETE FROM tags WHERE trajectory_id = ? AND tag = ?", [(int(tid), t) for t in removed]
    )
    _log(conn, "untag", tid, {"tags": removed}, {"tags": []})


def set_deleted(conn: sqlite3.Connection, tid: int, deleted: bool) -> None:
    """Soft-delete (``True``) or restore (``False``) ``tid``."""
    _, now = _row(conn, tid)
    if bool(now) == deleted:
        state = "already deleted" if deleted else "not deleted"
        raise StateConflictError(f"trajectory {tid} is {state}")
    conn.execute("UPDATE trajectories SET deleted = ? WHERE id = ?", (int(deleted), int(tid)))
    _log(conn, "delete" if deleted else "restore", tid, {"deleted": now}, {"deleted": int(deleted)})


def undo(conn: sqlite3.Connection) -> Edit:
    """Revert the newest edit not yet undone and mark it undone."""
    row = conn.execute(
        "SELECT seq, op, trajectory_id, before, after FROM undo_log WHERE undone = 0 "
        "ORDER BY seq DESC LIMIT 1"
    ).fetchone()
    if row is None:
        raise StoreError("nothing to undo: no relabel, tag, untag, delete or restore is left")
    seq, op, tid, before_s, after_s = row
    before, after = json.loads(before_s), json.loads(after_s)
    if op == "relabel":
        conn.execute("UPDATE trajectories SET label = ? WHERE id = ?", (before["label"], tid))
    elif op == "tag":
        conn.executemany(
            "DELETE FROM tags WHERE trajectory_id = ? AND tag = ?",
            [(tid, t) for t in after["tags"]],
        )
    elif op == "untag":
        conn.executemany("INSERT INTO tags VALUES (?, ?)", [(tid, t) for t in before["tags"]])
    elif op in ("delete", "restore"):
        conn.execute("UPDATE trajectories SET deleted = ? WHERE id = ?", (before["deleted"], tid))
    else:
        raise StoreError(f"undo log entry {seq} has unknown operation {op!r}")
    conn.execute("UPDATE undo_log SET undone = 1 WHERE seq = ?", (seq,))
    return Edit(seq, op, tid, before, after)
