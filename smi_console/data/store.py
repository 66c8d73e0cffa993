"""The embedded dataset store: one directory, one SQLite database, nothing lost.

Every write (an append, a batch, a relabel, a tag, a delete, an undo) is one SQLite
transaction in WAL mode with ``synchronous=FULL``: it is either fully on disk or not at
all, a killed writer leaves every committed trajectory readable, and readers in other
processes see a consistent snapshot while one writer appends.

Example:
    >>> with Store.create("data/demo") as store:
    ...     tid = store.append(signals, TrajectoryMeta(label="push", side="right"))
    ...     X, y, records = store.arrays()
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from smi_console.classes import CLASS_SLUGS, class_index
from smi_console.data import edits
from smi_console.data.check import CheckReport, check_store
from smi_console.data.codec import CODECS, Codec
from smi_console.data.connection import StoreConnection
from smi_console.data.meta import PATCH_SIDES, SOURCES, SUPPORTS, TrajectoryMeta
from smi_console.data.queries import (
    insert,
    prepare,
    read_signals,
    records_by_id,
    select_records,
    unknown_id,
)
from smi_console.data.records import (
    Arrays,
    Edit,
    Trajectory,
    TrajectoryRecord,
    check_tag,
)
from smi_console.data.schema import (
    CREATING_NAME,
    FORMAT_NAME,
    SCHEMA_VERSION,
    connect,
    db_path,
    initialise,
)
from smi_console.errors import (
    ShapeError,
    StateConflictError,
    StoreError,
    check_choice,
)
from smi_console.skin.frame import FRAME_WIDTH, TRAJECTORY_STEPS

CountBy = Literal["label", "side", "operator", "support", "source"]
COUNT_BY: tuple[CountBy, ...] = ("label", "side", "operator", "support", "source")
_DOMAINS: dict[str, tuple[str, ...]] = {
    "label": CLASS_SLUGS,
    "side": PATCH_SIDES,
    "support": SUPPORTS,
    "source": SOURCES,
}


class Store(StoreConnection):
    """A dataset of labelled ``(T, 301)`` skin trajectories in one directory.

    Build one with :meth:`create` or :meth:`open`; use it as a context manager or call
    :meth:`close`. One ``Store`` may be shared by threads (calls are serialised).
    """

    # ----------------------------------------------------------------- lifecycle
    @classmethod
    def create(
        cls,
        path: str | os.PathLike[str],
        *,
        exist_ok: bool = False,
        steps: int | None = TRAJECTORY_STEPS,
        codec: Codec = "shuffle-zlib",
    ) -> Store:
        """Create an empty store in directory ``path`` (created if missing).

        Args:
            path: the dataset directory; it must be empty or not exist.
            exist_ok: if a store already exists there, open it instead of failing.
            steps: trajectory length T every append must have; ``None`` accepts any T.
            codec: how signals are encoded on disk (both are loss-free).
        """
        path = Path(path)
        check_choice("signal codec", codec, CODECS)
        if steps is not None and (isinstance(steps, bool) or int(steps) < 1):
            raise StoreError(f"steps must be a positive integer or None, got {steps!r}")
        if db_path(path).exists():
            if exist_ok:
                return cls.open(path)
            raise StateConflictError(
                f"a store already exists in {path} (open it, or pass exist_ok=True)"
            )
        leftovers = [p.name for p in path.iterdir()] if path.is_dir() else []
        if (path.exists() and not path.is_dir()) or set(leftovers) - {CREATING_NAME}:
            raise StoreError(f"{path} exists and is not an empty directory")
        path.mkdir(parents=True, exist_ok=True)
        initialise(
            path,
            {
                "format": FORMAT_NAME,
                "schema_version": str(SCHEMA_VERSION),
                "created": repr(time.time()),
                "steps": "" if steps is None else str(int(steps)),
                "width": str(FRAME_WIDTH),
                "codec": codec,
            },
        )
        return cls.open(path)

    @classmethod
    def open(cls, path: str | os.PathLike[str], *, readonly: bool = False) -> Store:
        """Open the store in directory ``path``.

        Raises:
            StoreError: no store there.
            CorruptFileError: the database is not readable.
            SchemaVersionError: written by a newer version of this code.
        """
        path = Path(path)
        db = db_path(path)
        if not db.is_file():
            raise StoreError(f"no store in {path} (expected {db}); create one with Store.create")
        return cls(path, connect(db, readonly=readonly), readonly=readonly)

    def __len__(self) -> int:
        return int(self._sql("SELECT COUNT(*) FROM trajectories WHERE deleted = 0")[0][0])

    # -------------------------------------------------------------------- writes
    def append(self, signals: np.ndarray, meta: TrajectoryMeta) -> int:
        """Store one trajectory; returns its id. Nothing is stored if anything is invalid."""
        return self.append_many([(signals, meta)])[0]

    def append_many(self, items: Iterable[tuple[np.ndarray, TrajectoryMeta]]) -> list[int]:
        """Store several trajectories in one transaction (all or none); returns their ids."""
        rows = [prepare(i, s, m, self.steps, self.codec) for i, (s, m) in enumerate(items)]
        with self._write("appending") as conn:
            return [insert(conn, row) for row in rows]

    def relabel(self, tid: int, label: str) -> None:
        """Give trajectory ``tid`` the class ``label`` (undoable)."""
        class_index(label)
        with self._write("relabelling") as conn:
            edits.relabel(conn, tid, label)

    def tag(self, tid: int, *tags: str) -> None:
        """Add ``tags`` to trajectory ``tid`` (tags it already has are kept; undoable)."""
        for t in tags:
            check_tag(t)
        with self._write("tagging") as conn:
            edits.tag(conn, tid, tags)

    def untag(self, tid: int, *tags: str) -> None:
        """Remove ``tags`` from trajectory ``tid``; every tag must be present (undoable)."""
        with self._write("untagging") as conn:
            edits.untag(conn, tid, tags)

    def delete(self, tid: int) -> None:
        """Soft-delete trajectory ``tid``: hidden from reads, kept on disk (undoable)."""
        with self._write("deleting") as conn:
            edits.set_deleted(conn, tid, True)

    def restore(self, tid: int) -> None:
        """Bring back a soft-deleted trajectory (undoable)."""
        with self._write("restoring") as conn:
            edits.set_deleted(conn, tid, False)

    def undo(self) -> Edit:
        """Undo the most recent relabel/tag/untag/delete/restore not yet undone.

        Repeated calls walk further back. Appends are not undoable (delete instead).

        Raises:
            StoreError: nothing left to undo.
        """
        with self._write("undoing") as conn:
            return edits.undo(conn)

    def history(self, limit: int = 20) -> list[Edit]:
        """The most recent edits that can still be undone, newest first."""
        rows = self._sql(
            "SELECT seq, op, trajectory_id, before, after FROM undo_log WHERE undone = 0 "
            "ORDER BY seq DESC LIMIT ?",
            (int(limit),),
        )
        return [Edit(s, o, t, json.loads(b), json.loads(a)) for s, o, t, b, a in rows]

    # --------------------------------------------------------------------- reads
    def get(self, tid: int, *, verify: bool = True) -> Trajectory:
        """The signals and record of trajectory ``tid`` (deleted ones too)."""
        with self._read("reading") as conn:
            record = select_records(conn, "WHERE id = ?", (int(tid),))
            if not record:
                raise unknown_id(conn, tid)
            return Trajectory(
                read_signals(conn, record[0], verify=verify, where=str(self._path)), record[0]
            )

    def record(self, tid: int) -> TrajectoryRecord:
        """The record of trajectory ``tid`` without its signals."""
        with self._read("reading") as conn:
            record = select_records(conn, "WHERE id = ?", (int(tid),))
            if not record:
                raise unknown_id(conn, tid)
            return record[0]

    def records(
        self,
        *,
        label: str | None = None,
        side: str | None = None,
        operator: str | None = None,
        source: str | None = None,
        support: str | None = None,
        tag: str | None = None,
        include_deleted: bool = False,
    ) -> list[TrajectoryRecord]:
        """Records matching every given filter, in id order (soft-deleted ones hidden)."""
        where, args = [], []
        for column, value in (
            ("label", label),
            ("side", side),
            ("operator", operator),
            ("source", source),
            ("support", support),
        ):
            if value is None:
                continue
            if column in _DOMAINS:
                check_choice(column, value, _DOMAINS[column])
            where.append(f"{column} = ?")
            args.append(value)
        if tag is not None:
            where.append("id IN (SELECT trajectory_id FROM tags WHERE tag = ?)")
            args.append(tag)
        if not include_deleted:
            where.append("deleted = 0")
        clause = ("WHERE " + " AND ".join(where)) if where else ""
        with self._read("listing") as conn:
            return select_records(conn, clause, tuple(args))

    def arrays(
        self,
        ids: Sequence[int] | None = None,
        *,
        classes: Sequence[str] | None = None,
        verify: bool = True,
    ) -> Arrays:
        """Stack trajectories into training arrays.

        Args:
            ids: which trajectories, in this order; ``None`` means every non-deleted one
                (in id order, restricted to ``classes`` if given).
            classes: label order for ``y``; default :data:`smi_console.classes.CLASS_SLUGS`.
                With explicit ``ids`` every label must be in it.
            verify: check each trajectory's SHA-256 while reading.

        Returns:
            ``X (N, T, 301)`` float32, ``y (N,)`` int64 label indices, the records.
        """
        order = tuple(CLASS_SLUGS if classes is None else classes)
        for c in order:
            class_index(c)
        with self._read("reading arrays") as conn:
            if ids is None:
                recs = [
                    r for r in select_records(conn, "WHERE deleted = 0", ()) if r.label in order
                ]
            else:
                recs = records_by_id(conn, ids)
            steps = {r.steps for r in recs}
            if len(steps) > 1:
                raise ShapeError(f"trajectories have different lengths {sorted(steps)}; pick ids")
            t = steps.pop() if steps else (self.steps or TRAJECTORY_STEPS)
            X = np.empty((len(recs), t, FRAME_WIDTH), np.float32)
            for i, r in enumerate(recs):
                X[i] = read_signals(conn, r, verify=verify, where=str(self._path))
        y = np.asarray([class_index(r.label, order) for r in recs], dtype=np.int64)
        return Arrays(X, y, recs)

    def iter_trajectories(
        self, ids: Iterable[int] | None = None, *, verify: bool = True
    ) -> Iterator[Trajectory]:
        """Yield trajectories one at a time (bounded memory); default all non-deleted."""
        chosen = [r.id for r in self.records()] if ids is None else list(ids)
        for tid in chosen:
            yield self.get(tid, verify=verify)

    def counts(self, by: CountBy = "label", *, include_deleted: bool = False) -> dict[str, int]:
        """Number of trajectories per value of ``by``; known domains list zeros too."""
        check_choice("count key", by, COUNT_BY)
        where = "" if include_deleted else "WHERE deleted = 0"
        rows = self._sql(f"SELECT {by}, COUNT(*) FROM trajectories {where} GROUP BY {by}")
        found = {k: int(n) for k, n in rows}
        if by in _DOMAINS:
            return {k: found.get(k, 0) for k in _DOMAINS[by]}
        return dict(sorted(found.items()))

    def data_hash(self, ids: Iterable[int] | None = None) -> str:
        """Stable content hash of signals and labels (model provenance).

        Independent of ids, tags and the order of ``ids``; default all non-deleted.
        """
        with self._read("hashing") as conn:
            recs = (
                select_records(conn, "WHERE deleted = 0", ())
                if ids is None
                else (records_by_id(conn, sorted(set(ids))))
            )
        h = hashlib.sha256(b"smi-data-hash/1\n")
        for r in sorted(recs, key=lambda r: r.id):
            h.update(f"{r.signal_sha256} {r.label}\n".encode())
        return h.hexdigest()

    def check(self) -> CheckReport:
        """Verify integrity: SQLite structure, every row's signals and hash, no orphans."""
        with self._lock:
            return check_store(self._connection(), self._path)
