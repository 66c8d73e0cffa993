"""Helper processes for the store's crash and concurrency tests (run as scripts).

``python workers.py write DIR FIRST_SEED``: append synthetic trajectories (and edit some)
forever, printing ``begin`` before and ``committed ID SEED`` after every commit, until
killed. ``python workers.py append DIR FIRST_SEED N``: append N trajectories one by one.
``python workers.py read DIR N TIMEOUT``: read the whole store repeatedly until it holds
N trajectories, checking every signal against its seed; prints a JSON summary.
"""

from __future__ import annotations

import json
import random
import sys
import time

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.data import Store, TrajectoryMeta

STEPS = 375


def synthetic(seed: int, steps: int = STEPS) -> tuple[np.ndarray, TrajectoryMeta]:
    """A reproducible random trajectory (values in [0, 1]) and its metadata."""
    rng = np.random.default_rng(seed)
    signals = rng.random((steps, 301), dtype=np.float32)
    meta = TrajectoryMeta(
        label=CLASS_SLUGS[seed % len(CLASS_SLUGS)],
        side=("left", "right")[seed % 2],
        support=("elastomer", "pla")[(seed // 2) % 2],
        operator=("alice", "bob", "carol")[seed % 3],
        seed=seed,
        tags=("synthetic",) if seed % 4 == 0 else (),
        params={"force_n": round(1.0 + seed % 7 * 0.5, 2)},
        created=1_700_000_000.0 + seed,
    )
    return signals, meta


def _write(directory: str, seed: int) -> None:
    rng = random.Random(seed)
    with Store.open(directory) as store:
        print("ready", flush=True)
        while True:
            print("begin", flush=True)
            if rng.random() < 0.8:
                n = rng.randint(1, 4)
                items = [synthetic(seed + k) for k in range(n)]
                ids = store.append_many(items)
                for tid, (_, meta) in zip(ids, items, strict=True):
                    print(f"committed {tid} {meta.seed}", flush=True)
                seed += n
            else:
                recs = store.records()
                if recs:
                    store.tag(rng.choice(recs).id, f"t{rng.randint(0, 9)}")
                print("edited", flush=True)


def _append(directory: str, seed: int, n: int) -> None:
    with Store.open(directory) as store:
        for k in range(n):
            store.append(*synthetic(seed + k))


def _read(directory: str, n: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    seen: list[int] = []
    errors: list[str] = []
    with Store.open(directory, readonly=True) as store:
        while time.monotonic() < deadline:
            X, _, recs = store.arrays()
            for x, r in zip(X, recs, strict=True):
                if not np.array_equal(x, synthetic(r.meta.seed)[0]):
                    errors.append(f"trajectory {r.id} differs from seed {r.meta.seed}")
            if seen and len(recs) < seen[-1]:
                errors.append(f"count went down from {seen[-1]} to {len(recs)}")
            seen.append(len(recs))
            if len(recs) >= n:
                break
    print(json.dumps({"counts": seen, "errors": errors[:10]}), flush=True)


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "write":
        _write(args[0], int(args[1]))
    elif cmd == "append":
        _append(args[0], int(args[1]), int(args[2]))
    elif cmd == "read":
        _read(args[0], int(args[1]), float(args[2]))
    else:
        raise SystemExit(f"unknown command {cmd!r}; valid: write, append, read")
