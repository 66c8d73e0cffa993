"""Retraining in its own process: progress, 409 while running, cancel, registered results."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from smi_console.server import (
    ConsoleState,
    IdleLoop,
    ModelRegistry,
    ServerConfig,
    TrainingJobs,
    create_app,
)
from smi_console.server.procinfo import process_alive
from tests.server.conftest import LOCAL, fill_store

CLASSES = ("push", "pull", "no-touch")


@pytest.fixture
def training(tmp_path: Path):
    loop = IdleLoop()
    loop.start()
    registry = ModelRegistry(tmp_path / "models")
    state = ConsoleState(
        ServerConfig(port=0, viser=False),
        loop,
        dataset=fill_store(tmp_path / "data", CLASSES, per_class=5),
        registry=registry,
    )
    # "nice": the job tests run beside other CPU users; the idle policy is the console's default
    state.jobs = TrainingJobs(
        registry, priority="nice", on_change=lambda: setattr(state.revs, "job", state.revs.job + 1)
    )
    yield state, TestClient(create_app(state), base_url=LOCAL)
    state.jobs.close()
    loop.stop()
    state.dataset.close()


def _wait(client: TestClient, states: set[str], timeout: float = 120.0) -> dict:
    t0 = time.monotonic()
    while True:
        s = client.get("/api/train").json()
        if s["state"] in states:
            return s
        assert time.monotonic() - t0 < timeout, s
        time.sleep(0.2)


def test_retrain_reports_epochs_registers_a_version_and_it_can_be_activated(training) -> None:
    state, client = training
    r = client.post("/api/train", json={"epochs": 4, "fine_tune": False, "hidden": 16})
    assert r.status_code == 200, r.text
    assert r.json()["state"] == "running"
    again = client.post("/api/train", json={"epochs": 1})
    assert again.status_code == 409 and "already running" in again.json()["detail"]
    done = _wait(client, {"done", "failed", "cancelled"})
    assert done["state"] == "done", done.get("error")
    assert [h["epoch"] for h in done["history"]] == [1, 2, 3, 4]
    assert all(h["loss"] > 0 for h in done["history"])
    m = done["metrics"]
    assert 0.0 <= m["acc"] <= 1.0 and len(m["per_class"]) == 17
    assert len(m["confusion"]) == 17 and sum(map(sum, m["confusion"])) > 0
    models = client.get("/api/models").json()
    assert models["active"] is None and models["items"][0]["version"] == done["version"]
    assert models["items"][0]["data_hash"] == state.dataset.data_hash()
    assert (Path(models["items"][0]["path"]) / "model.json").is_file()
    assert client.post(f"/api/models/{done['version']}/activate").status_code == 200
    assert state.revs.job > 0
    streamed = json.loads(state.encoded_stream())["job"]  # a summary, not the whole history
    assert streamed["state"] == "done" and streamed["epoch"] == 4
    assert streamed["last"] == done["history"][-1] and "history" not in streamed


def test_a_cancelled_retrain_leaves_no_version(training) -> None:
    state, client = training
    client.post("/api/train", json={"epochs": 200, "fine_tune": False, "hidden": 16})
    t0 = time.monotonic()
    while not client.get("/api/train").json()["history"]:
        assert time.monotonic() - t0 < 60
        time.sleep(0.2)
    assert client.post("/api/train/cancel").status_code == 200
    s = _wait(client, {"done", "failed", "cancelled"}, timeout=30)
    assert s["state"] == "cancelled"
    assert client.get("/api/models").json()["items"] == []
    assert client.post("/api/train/cancel").status_code == 400


_SERVER = """
import sys, time
from pathlib import Path
from smi_console.server import ModelRegistry, TrainingJobs
from tests.server.conftest import fill_store

root = Path(sys.argv[1])
fill_store(root / "data", ("push", "pull", "no-touch"), per_class=5).close()
jobs = TrainingJobs(ModelRegistry(root / "models"), priority="nice")
jobs.start(root / "data", {"epochs": 100000, "hidden": 16, "fine_tune": False})
while sys.argv[2] == "training" and jobs.status()["epoch"] < 1:
    time.sleep(0.1)
print(jobs._proc.pid, jobs.status()["version"], flush=True)
time.sleep(600)
"""


@pytest.mark.parametrize("when", ["starting", "training"])
def test_a_retrain_dies_with_its_server_and_leaves_no_model_folder(tmp_path: Path, when) -> None:
    """kill -9 of the server during a retrain: the training process stops within a few
    batches (it used to run on at ~95 % of a core) and removes its unfinished folder.

    ``starting``: killed while the training process still starts up (imports torch). It
    used to take the re-parented parent id for its server's and train to the end (found
    by ``bench kills``)."""
    import os
    import signal
    import subprocess
    import sys

    server = subprocess.Popen(
        [sys.executable, "-c", _SERVER, str(tmp_path), when],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    try:
        pid, version = server.stdout.readline().split()
        child = int(pid)
        folder = tmp_path / "models" / version
        assert folder.is_dir()
        os.kill(server.pid, signal.SIGKILL)
        server.wait(10)
        t0 = time.monotonic()
        while process_alive(child):
            assert time.monotonic() - t0 < 60, "the training process outlived its server"
            time.sleep(0.2)
        assert not folder.exists()
    finally:
        server.kill()


def test_cpu_share_is_measured_over_a_full_window() -> None:
    from smi_console.server.jobs import CpuShare

    share = CpuShare(window_s=10.0, min_share=0.05)
    assert share.add(0.0, 0.0) is None  # no full window yet
    assert share.add(5.0, 0.1) is None
    assert share.add(10.0, 0.2) == pytest.approx(0.02)
    assert "2 % of a core" in share.waiting(0.02) and share.waiting(0.5) is None
    assert share.add(20.0, 8.2) == pytest.approx(0.8)  # the window slid: (8.2-0.2)/10
    assert share.waiting(None) is None


@pytest.mark.parametrize(("target", "starved"), [("sleeper", True), ("spinner", False)])
def test_a_retrain_without_cpu_says_it_is_waiting(tmp_path: Path, target, starved) -> None:
    jobs = TrainingJobs(
        ModelRegistry(tmp_path / "models"),
        target=f"tests.server.job_targets:{target}",
        priority="nice",
        starved_s=1.0,
    )
    try:
        jobs.start(tmp_path, {"epochs": 1})
        t0 = time.monotonic()  # spawn and imports (busy), then windows of the target
        while time.monotonic() - t0 < (15.0 if starved else 4.0):
            s = jobs.summary()
            assert s["state"] == "running", s
            if starved and s["waiting"]:
                break
            assert starved or not s["waiting"], s
            time.sleep(0.2)
        assert bool(s["waiting"]) is starved, s
        if starved:
            assert "waiting for CPU" in s["waiting"]
        jobs.cancel()
        t0 = time.monotonic()
        while jobs.running():
            assert time.monotonic() - t0 < 20
            time.sleep(0.1)
        assert jobs.summary()["waiting"] is None
    finally:
        jobs.close()


def test_a_fine_tune_is_a_quick_update_compared_on_the_same_trajectories(training) -> None:
    """The console's default retrain of an active model: 10 epochs at 2e-4 on what it did
    not know plus a replay drawn each epoch; the comparison's baseline is the active model measured on the
    new model's validation trajectories, not its own stored numbers."""
    from tests.server.conftest import learnable_trajectories

    state, client = training
    client.post("/api/train", json={"epochs": 1, "fine_tune": False, "hidden": 16})
    first = _wait(client, {"done", "failed", "cancelled"})
    assert first["state"] == "done", first.get("error")
    assert first["options"]["replay"] is None and first["options"]["epochs"] == 1
    client.post(f"/api/models/{first['version']}/activate")
    state.dataset.call(lambda s: s.append_many(learnable_trajectories(CLASSES, 3, seed=5)))
    started = client.post("/api/train", json={"fine_tune": True}).json()
    assert started["options"]["epochs"] == 10 and started["options"]["lr"] == 2e-4
    assert started["options"]["replay"] == 250 and started["options"]["replay_each_epoch"]
    assert started["current"]["metrics"]["acc"] == first["metrics"]["acc"]  # stored, so far
    done = _wait(client, {"done", "failed", "cancelled"})
    assert done["state"] == "done", done.get("error")
    replay = done["metrics"]["replay"]
    # 250 > known: each epoch replays every known training trajectory
    assert replay["new"] > 0 and replay["replayed"] == replay["known"] == replay["pool"] > 0
    assert replay["each_epoch"] is True
    cur = done["current"]
    assert cur["same_split"] is True and cur["metrics"]["n_val"] == done["metrics"]["n_val"]
    assert 0.0 <= cur["metrics"]["acc"] <= 1.0 and len(cur["metrics"]["per_class"]) == 17
    assert "baseline" not in done["metrics"]  # the registry keeps the new model's own
    fresh = client.post("/api/train", json={"fine_tune": False, "hidden": 16}).json()
    assert fresh["options"]["epochs"] == 20 and fresh["options"]["replay"] is None
    client.post("/api/train/cancel")
    _wait(client, {"done", "failed", "cancelled"}, timeout=60)
