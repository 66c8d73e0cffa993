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

from smi_console.classes import CLASS_SLUGS
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.records import check_tag
from smi_console.data.trained import signal_key
from smi_console.errors import StateConflictError, UnknownNameError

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
        "action_step": m.action_step,
        "prior_label": m.prior_label,
        "created": float(m.created),
        "deleted": bool(getattr(rec, "deleted", False)),
        "steps": int(getattr(rec, "steps", 0)),
        "key": signal_key(getattr(rec, "signal_sha256", "")),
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
        self._groups: list[int] = []  # store undo entries written per user action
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
        """Relabel and/or tag one trajectory; returns its new record.

        Everything is checked before the first write (the id exists and is not deleted,
        the label is a class, every added tag is valid, every removed tag is present), so
        a rejected edit changes nothing. The writes of one edit form one undo step.

        Raises:
            UnknownNameError: unknown id, class or a removed tag the trajectory lacks.
            StateConflictError: the trajectory is deleted.
            StoreError: an added tag is invalid.
        """

        def _edit() -> dict[str, Any]:
            s = self._store
            rec = s.record(trajectory_id)  # raises listing the valid ids
            if label is None and not add_tags and not remove_tags:
                return record_json(rec)
            if getattr(rec, "deleted", False):
                raise StateConflictError(
                    f"cannot edit trajectory {trajectory_id}: it is deleted (undo first)"
                )
            if label is not None and label not in CLASS_SLUGS:
                raise UnknownNameError("contact-motion class", label, CLASS_SLUGS)
            for t in add_tags:
                check_tag(t)
            present = list(rec.meta.tags)
            for t in remove_tags:
                if t not in present:
                    raise UnknownNameError(f"tag of trajectory {trajectory_id}", t, present)
            if label is not None:
                s.relabel(trajectory_id, label)
            if add_tags:
                s.tag(trajectory_id, *add_tags)
            if remove_tags:
                s.untag(trajectory_id, *remove_tags)
            self._groups.append((label is not None) + bool(add_tags) + bool(remove_tags))
            return record_json(s.record(trajectory_id))

        return self._call(_edit)

    def delete(self, trajectory_id: int) -> None:
        """Soft-delete one trajectory (undoable)."""

        def _delete() -> None:
            self._store.delete(trajectory_id)
            self._groups.append(1)

        self._call(_delete)

    def undo(self) -> dict[str, Any]:
        """Undo the last user action (one edit, one delete); returns what was undone.

        An edit that both relabelled and tagged wrote several store undo entries; they
        are undone together. Actions of an earlier run of the console (no group known)
        are undone one store entry at a time.
        """

        def _undo() -> dict[str, Any]:
            n = self._groups.pop() if self._groups else 1
            ops = []
            for _ in range(n):
                e = self._store.undo()
                ops.append(e.op)
            return {"op": "+".join(reversed(ops)), "id": int(e.trajectory_id)}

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
