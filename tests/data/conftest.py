from __future__ import annotations

import pytest

from smi_console.data import Store
from tests.data.workers import synthetic


@pytest.fixture
def store(tmp_path):
    """A store with 12 synthetic trajectories (seeds 0..11), closed after the test."""
    s = Store.create(tmp_path / "store")
    s.append_many([synthetic(seed) for seed in range(12)])
    yield s
    s.close()


def snapshot(store: Store) -> tuple:
    """Everything a failed operation must leave unchanged."""
    return (
        store.records(include_deleted=True),
        store.data_hash(store_ids(store)),
        store.history(limit=1000),
        sorted(p.name for p in store.path.iterdir() if not p.name.endswith(("-wal", "-shm"))),
    )


def store_ids(store: Store) -> list[int]:
    return [r.id for r in store.records(include_deleted=True)]
