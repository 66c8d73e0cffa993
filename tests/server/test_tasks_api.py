"""The task routes: list, load a task's scene, run / resume / stop the demo, bad requests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from smi_console.paths import default_model_dir
from smi_console.server import ConsoleState, ServerConfig, create_app
from smi_console.server.adapter import build_live_loop
from tests.server.conftest import LOCAL


@pytest.fixture(scope="module")
def sim_client() -> Iterator[TestClient]:
    """The app on the real loop (on the request's thread: a scene change is done at once),
    not started: the tests look at what the requests did, not at real time."""
    loop = build_live_loop(default_model_dir())
    state = ConsoleState(ServerConfig(port=0, viser=False), loop)
    with TestClient(create_app(state), base_url=LOCAL) as c:
        c.loop = loop  # type: ignore[attr-defined]
        yield c
    loop.stop()


def test_the_tasks_are_listed_with_their_steps(sim_client: TestClient) -> None:
    r = sim_client.get("/api/tasks")
    assert r.status_code == 200, r.text
    doc = r.json()
    assert [t["name"] for t in doc["tasks"]] == ["coffee", "box", "cart"]
    assert doc["loaded"] == "none" and doc["can_load"] and doc["note"] == ""
    box = next(t for t in doc["tasks"] if t["name"] == "box")
    assert box["title"] == "move box" and len(box["steps"]) == 6 and box["time_limit_s"] > 0


def test_loading_a_task_puts_its_status_in_the_tick(sim_client: TestClient) -> None:
    assert sim_client.post("/api/demo", json={"action": "run"}).status_code == 409  # no task
    r = sim_client.put("/api/task", json={"task": "box"})
    assert r.status_code == 200 and r.json() == {"queued": "task", "task": "box"}
    assert sim_client.loop.model.body("box") is not None  # type: ignore[attr-defined]
    task = sim_client.get("/api/status").json()["task"]
    assert task["task"] == "box" and task["state"] == "loaded" and task["steps"] == 6
    assert sim_client.get("/api/tasks").json()["loaded"] == "box"
    r = sim_client.post("/api/demo", json={"action": "resume"})
    assert r.status_code == 409 and "nothing to resume" in r.json()["detail"]
    r = sim_client.post("/api/demo", json={"action": "run", "seed": 4})
    assert r.status_code == 200 and r.json() == {"queued": "demo", "action": "run", "seed": 4}
    assert sim_client.put("/api/task", json={"task": "none"}).status_code == 200
    assert sim_client.get("/api/tasks").json()["loaded"] == "none"


@pytest.mark.parametrize(
    ("method", "path", "body"),
    [
        ("put", "/api/task", {"task": "kitchen"}),
        ("put", "/api/task", {}),
        ("post", "/api/demo", {"action": "dance"}),
        ("post", "/api/demo", {"action": "run", "seed": -1}),
        ("post", "/api/demo", {"action": "run", "seed": "3"}),
        ("post", "/api/inject", {"motion": "push", "operator": "/etc/op.toml"}),
    ],
)
def test_bad_requests_get_a_422_that_says_what(sim_client, method, path, body) -> None:
    r = getattr(sim_client, method)(path, json=body)
    assert r.status_code == 422, r.text
    assert r.json()["detail"]


def test_an_idle_console_cannot_load_a_task(client: TestClient) -> None:
    doc = client.get("/api/tasks").json()
    assert not doc["can_load"] and "simulation is off" in doc["note"]
    r = client.put("/api/task", json={"task": "coffee"})
    assert r.status_code == 409 and "cannot load a task" in r.json()["detail"]


def test_a_demo_needs_a_classifier(tmp_path: Path) -> None:
    loop = build_live_loop(None, task="coffee")
    state = ConsoleState(ServerConfig(port=0, viser=False), loop)
    try:
        with TestClient(create_app(state), base_url=LOCAL) as c:
            r = c.post("/api/demo", json={"action": "run"})
            assert r.status_code == 409 and "activate a model" in r.json()["detail"]
    finally:
        loop.stop()
