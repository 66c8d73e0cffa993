"""The trajectory store as the console uses it: one worker thread, JSON-ready results.

Every store call runs on a single dedicated thread, so calls are serialised (several tabs
cannot interleave edits) and an SQLite connection is only ever used by the thread that
opened it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from smi_console.data.meta import TrajectoryMeta

T = TypeVar("T")


def record_json(rec: Any) -> dict[str, Any]:
    """A store record as JSON (id, label, side, operator, source, tags, steps, ...)."""
    m = rec.meta
    return {
        "id": int(rec.id),
        "label": m.label,
        "side": m.side,
        "support": m.support,
        "operator": m.operator,
        "source": m.source,
        "tags": list(m.tags),
        "seed": m.seed,
        "onset_step": m.onset_step,
        "prior_label": m.prior_label,
        "created": float(m.created),
        "deleted": bool(getattr(rec, "deleted", False)),
        "steps": int(getattr(rec, "steps", 0)),
    }


class Dataset:
    """A :class:`smi_console.data.store.Store` behind one worker thread.

    Args:
        directory: store folder; created on first use.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="smi-store")
        self._store: Any = None
        self._closed = threading.Event()
        self._call(self._open)

    def _open(self) -> None:
        from smi_console.data.store import Store

        self._store = Store.create(self.directory, exist_ok=True)

    def _call(self, fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
        return self._pool.submit(fn, *args, **kwargs).result()

    def close(self) -> None:
        """Close the store and end the worker thread."""
        if self._closed.is_set():
            return
        self._closed.set()

        def _close() -> None:
            close = getattr(self._store, "close", None)
            if close is not None:
                close()

        self._pool.submit(_close).result()
        self._pool.shutdown(wait=True)

    def list(self, **filters: Any) -> list[dict[str, Any]]:
        """Records matching ``label``/``side``/``operator``/``source``/``support``/``tag``."""
        kw = {k: v for k, v in filters.items() if v not in (None, "")}
        return self._call(lambda: [record_json(r) for r in self._store.records(**kw)])

    def get(self, trajectory_id: int) -> tuple[np.ndarray, dict[str, Any]]:
        """The ``(T, 301)`` signals and the record of one trajectory."""

        def _get() -> tuple[np.ndarray, dict[str, Any]]:
            traj = self._store.get(trajectory_id)
            return np.asarray(traj.signals), record_json(traj.record)

        return self._call(_get)

    def add(self, signals: np.ndarray, meta: TrajectoryMeta) -> int:
        """Store one ``(T, 301)`` trajectory; returns its id."""
        return int(self._call(self._store.append, signals, meta))

    def edit(
        self,
        trajectory_id: int,
        *,
        label: str | None = None,
        add_tags: tuple[str, ...] = (),
        remove_tags: tuple[str, ...] = (),
    ) -> dict[str, Any]:
        """Relabel and/or tag one trajectory; returns its new record."""

        def _edit() -> dict[str, Any]:
            s = self._store
            s.record(trajectory_id)  # raises for an unknown id before changing anything
            if label is not None:
                s.relabel(trajectory_id, label)
            for t in add_tags:
                s.tag(trajectory_id, t)
            for t in remove_tags:
                s.untag(trajectory_id, t)
            return record_json(s.record(trajectory_id))

        return self._call(_edit)

    def delete(self, trajectory_id: int) -> None:
        """Soft-delete one trajectory (undoable)."""
        self._call(self._store.delete, trajectory_id)

    def undo(self) -> dict[str, Any]:
        """Undo the last edit; returns what was undone."""

        def _undo() -> dict[str, Any]:
            e = self._store.undo()
            return {"op": e.op, "id": int(e.trajectory_id)}

        return self._call(_undo)

    def counts(self) -> dict[str, int]:
        """Trajectories per class (deleted ones excluded)."""
        return self._call(
            lambda: {str(k): int(v) for k, v in self._store.counts(by="label").items()}
        )

    def data_hash(self) -> str:
        """Hash of the live (not deleted) data."""
        return str(self._call(self._store.data_hash))

    def call(self, fn: Callable[[Any], T]) -> T:
        """Run ``fn(store)`` on the store thread (export, import, training snapshots)."""
        return self._call(fn, self._store)
