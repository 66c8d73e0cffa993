"""A killed writer loses nothing; readers in other processes see consistent snapshots."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from smi_console.data import Store
from tests.data.workers import synthetic

WORKERS = str(Path(__file__).with_name("workers.py"))
KILLS = 20


def _start(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, WORKERS, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _assert_intact(directory: Path, committed: dict[int, int], known: dict[int, str]) -> int:
    """Check the store and every trajectory in it; ``known`` caches verified hashes.

    ``check()`` proves each blob matches its stored SHA-256, so a row verified against its
    seed once only needs its hash compared afterwards.
    """
    with Store.open(directory) as store:
        report = store.check()
        assert report.ok, str(report)
        records = {r.id: r for r in store.records()}
        for tid, seed in committed.items():
            assert records[tid].meta.seed == seed
        for tid, record in records.items():  # rows committed just before a kill count too
            if tid in known:
                assert record.signal_sha256 == known[tid]
                continue
            signals, _ = store.get(tid)
            assert signals.tobytes() == synthetic(record.meta.seed)[0].tobytes()
            known[tid] = record.signal_sha256
        return len(records)


def test_writer_killed_twenty_times_loses_no_committed_trajectory(tmp_path):
    directory = tmp_path / "store"
    Store.create(directory).close()
    rng = random.Random(1234)
    committed: dict[int, int] = {}
    known: dict[int, str] = {}
    mid_write = 0
    seed = 0
    for _ in range(KILLS):
        proc = _start("write", str(directory), str(seed))
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
        time.sleep(rng.uniform(0.02, 0.25))
        os.kill(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == -signal.SIGKILL
        lines = out.splitlines()
        for line in lines:
            if line.startswith("committed"):
                _, tid, s = line.split()
                committed[int(tid)] = int(s)
        mid_write += bool(lines) and lines[-1] == "begin"
        n = _assert_intact(directory, committed, known)
        assert n >= len(committed)
        seed += 1000  # the next writer's seeds never collide with earlier ones
    print(f"{len(committed)} trajectories committed, {mid_write}/{KILLS} kills inside a write")
    assert len(committed) >= KILLS  # the writers did commit work between the kills
    assert mid_write >= KILLS // 4  # and many kills landed inside a write


def test_readers_see_consistent_growing_snapshots_while_a_writer_appends(tmp_path):
    directory = tmp_path / "store"
    Store.create(directory).close()
    n = 40
    readers = [_start("read", str(directory), str(n), "60") for _ in range(2)]
    writer = _start("append", str(directory), "0", str(n))
    assert writer.wait(timeout=120) == 0, writer.stderr.read()
    for reader in readers:
        out, err = reader.communicate(timeout=120)
        assert reader.returncode == 0, err
        summary = json.loads(out)
        assert summary["errors"] == []
        counts = summary["counts"]
        assert counts[-1] == n
        assert len(set(counts)) >= 2  # it read while the writer was still appending
    assert _assert_intact(directory, {}, {}) == n


def test_two_writer_processes_appending_at_once_both_succeed(tmp_path):
    directory = tmp_path / "store"
    Store.create(directory).close()
    writers = [_start("append", str(directory), str(seed), "8") for seed in (0, 500)]
    for w in writers:
        assert w.wait(timeout=120) == 0, w.stderr.read()
    with Store.open(directory) as store:
        seeds = sorted(r.meta.seed for r in store.records())
        assert seeds == [*range(8), *range(500, 508)] and store.check().ok


def test_a_store_whose_creation_was_interrupted_can_be_created_again(tmp_path):
    directory = tmp_path / "store"
    directory.mkdir()
    (directory / ".store.sqlite.creating").write_bytes(b"half-written")
    with Store.create(directory) as store:
        assert len(store) == 0 and store.check().ok
