"""The typed answers of the API (issue 16): the schema declares every 200 body, and the
answers keep every key the console builds (FastAPI drops an undeclared key silently, so
a model that forgot one would break the page without an error)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from pydantic import BaseModel, TypeAdapter

from smi_console.server import ConsoleState, TrainingJobs, live
from smi_console.server.encode import snapshot_json
from smi_console.server.registry import normalize_metrics
from smi_console.server.schemas.live import LiveView
from smi_console.server.schemas.models import ModelList
from smi_console.server.schemas.record import Recording
from smi_console.server.schemas.status import Status
from smi_console.server.schemas.train import JobStatus
from smi_console.server.schemas.trajectories import TrajectoryFrames, TrajectoryList
from smi_console.server.suggest import suggestions

# What /api/status adds to the view and the stream's extras (built in the handler itself).
STATUS_OWN = {"uptime_s", "viser_url", "auth", "available", "last_inject"}
# The parts of the answers whose shape the console cannot know (see schemas/base.py).
LOOSE: set[str] = set()


def quick_trainer(
    data_dir: str, out_dir: str, options: dict[str, Any], *, report: Callable, cancelled: Callable
) -> dict[str, Any]:
    """A trainer (for the spawned training process) with the console trainer's shapes."""
    for epoch in (1, 2):
        report(
            {"epoch": epoch, "epochs": 2, "loss": 1.0 / epoch, "train_acc": 0.5, "val_acc": None}
        )
    return {
        "acc": 0.5,
        "ceiling": 0.9,
        "acc_after_action": 0.6,
        "acc_last": 0.7,
        "per_class": [0.5] * 16 + [None],
        "confusion": [[1] * 17 for _ in range(17)],
        "n_val": 3,
        "epochs": 2,
        "data_hash": "abc",
    }


def _key_diffs(answer: Any, source: Any, where: str = "") -> list[str]:
    """Where the answer's keys differ from those of the console's own dict, at any depth."""
    if isinstance(source, dict):
        if not isinstance(answer, dict):
            return [f"{where}: {type(answer).__name__} instead of an object"]
        out = []
        if set(answer) != set(source):
            dropped, added = sorted(set(source) - set(answer)), sorted(set(answer) - set(source))
            out.append(f"{where or '.'}: dropped {dropped}, added {added}")
        for k in set(answer) & set(source):
            out += _key_diffs(answer[k], source[k], f"{where}.{k}")
        return out
    if isinstance(source, list | tuple) and isinstance(answer, list):
        if len(answer) != len(source):
            return [f"{where}: {len(answer)} items instead of {len(source)}"]
        return [
            d
            for i, (a, s) in enumerate(zip(answer, source))
            for d in _key_diffs(a, s, f"{where}[{i}]")
        ]
    return []


def _serialised(model: Any, source: Any) -> Any:
    """What FastAPI sends for ``source`` under ``model``: validated, then serialised."""
    ta = TypeAdapter(model)
    return json.loads(ta.dump_json(ta.validate_python(source)))


def _until(cond: Callable[[], object], timeout: float = 30.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < timeout
        time.sleep(0.05)


def _schema_of(doc: dict, schema: dict) -> dict:
    while "$ref" in schema:
        schema = doc["components"]["schemas"][schema["$ref"].rsplit("/", 1)[1]]
    return schema


def test_every_api_operation_declares_a_typed_200_body(client: TestClient) -> None:
    doc = client.get("/openapi.json").json()
    ops = [
        (m, p, op) for p, o in doc["paths"].items() if p.startswith("/api/") for m, op in o.items()
    ]
    assert len(ops) > 20
    for method, path, op in ops:
        content = op["responses"]["200"]["content"]
        if path == "/api/export":  # a file, not JSON
            assert content == {
                "application/octet-stream": {"schema": {"type": "string", "format": "binary"}}
            }
            continue
        schema = content["application/json"]["schema"]
        bodies = [s for s in schema.get("anyOf", [schema]) if s != {"type": "null"}]
        assert bodies, (method, path)
        for body in map(lambda s: _schema_of(doc, s), bodies):
            assert body.get("type") == "object" and body.get("properties"), (method, path, body)
            assert body.get("description"), (method, path, "the model says what it is")

    loose = set()  # every part of every answer model that says nothing of its shape
    for name, model in doc["components"]["schemas"].items():
        for field, schema in model.get("properties", {}).items():
            for part in (_schema_of(doc, s) for s in schema.get("anyOf", [schema])):
                untyped = part == {} or (
                    part.get("type") == "object" and not part.get("properties")
                )
                if untyped and part.get("additionalProperties", True) is True:
                    loose.add(f"{name}.{field}")
    assert loose == LOOSE


def test_the_answers_keep_every_key_the_console_builds(
    client: TestClient, console_state: ConsoleState, tmp_path: Path
) -> None:
    """On a live console: a recording saved, a retrain done, a checkpoint's metrics."""
    state = console_state
    folder = tmp_path / "ckpt"
    folder.mkdir()
    (folder / "model.json").write_text("{}")
    shipped = {"val_acc": 0.7, "epochs": 3, "validation": {"acc": 0.7, "ceiling": 0.9}}
    entry = state.registry.add(folder, copy=True, metrics=normalize_metrics(shipped), note="x")
    state.registry.activate(entry.version)
    state.jobs = TrainingJobs(
        state.registry, target=f"{__name__}:quick_trainer", priority="nice", starved_s=1e9
    )
    try:
        idle = client.get("/api/train").json()
        assert idle == {"state": "idle", "history": []}
        client.post("/api/inject", json={"motion": "push", "patch": "both", "hold": True})
        assert client.post("/api/record", json={"label": "pull"}).status_code == 200
        _until(lambda: (state.recording or {}).get("finished"))
        r = client.post("/api/train", json={"epochs": 2, "fine_tune": False, "preset": "quick"})
        assert r.status_code == 200, r.text
        _until(lambda: state.jobs.status()["state"] != "running")

        status = client.get("/api/status").json()
        source = {**state.tick_json(with_frames=False), **state.extra_status()}
        assert set(status) - set(source) == STATUS_OWN
        assert set(status) == set(Status.model_fields)
        assert status["recording"]["ids"] and status["job"]["last"]  # the sparse keys came
        assert not _key_diffs({k: status[k] for k in source}, source)

        job = client.get("/api/train").json()
        assert job["state"] == "done" and job["metrics"]["confusion"], job.get("error")
        assert not _key_diffs(job, state.jobs.status())

        models = client.get("/api/models").json()
        versions = [asdict(v) for v in reversed(state.registry.versions())]
        assert not _key_diffs(models, {"active": entry.version, "items": versions})
        assert "val_acc" in models["items"][-1]["metrics"]  # a checkpoint's own keys stay

        assert not _key_diffs(client.get("/api/record").json(), state.recording)
        listed = client.get("/api/trajectories").json()
        assert listed["total"] == 2
        # the list adds "new" (not known to the active model) to each stored record
        assert not _key_diffs(listed["items"], [{**r, "new": None} for r in state.dataset.list()])
        one = client.get(f"/api/trajectories/{listed['items'][0]['id']}").json()
        assert not _key_diffs(one["record"], state.dataset.get(listed["items"][0]["id"])[1])
        tips = client.get("/api/suggestions").json()["items"]
        assert tips and not _key_diffs(tips, suggestions(entry.metrics, state.dataset.counts()))
        for model, answer in [
            (Status, status),
            (JobStatus, job),
            (ModelList, models),
            (TrajectoryList, listed),
            (TrajectoryFrames, one),
        ]:
            assert set(answer) <= set(model.model_fields), model
    finally:
        state.jobs.close()


@pytest.mark.parametrize(
    ("model", "source"),
    [
        (JobStatus, {"state": "idle", "history": []}),
        (
            JobStatus,
            {"state": "cancelled", "history": [{"epoch": 1, "loss": 1.0}], "error": None},
        ),
        (
            Recording,
            {
                "label": "push",
                "sides": ["right"],
                "steps": 375,
                "done": 12,
                "finished": True,
                "error": "x",
            },
        ),
        (Recording | None, None),
    ],
)
def test_keys_sent_only_in_some_states_stay_absent_otherwise(model: Any, source: Any) -> None:
    assert _serialised(model, source) == source


def test_the_simulated_loop_s_ticks_keep_every_key() -> None:
    """The simulated robot's loop sends what its hands do; a failed tick adds its error."""
    from smi_console.server.adapter import build_live_loop

    loop = build_live_loop(None)
    loop.start()
    try:
        loop.submit(live.Poke(side="left", cell=3))
        _until(lambda: (loop.snapshot().source.injecting or {}).get("left") is not None, 10.0)
        source = loop.loop.source
        read, failures = source.read, [1]

        def flaky(t: float) -> Any:
            if failures:
                failures.pop()
                raise RuntimeError("sensor bus fault")
            return read(t)

        def tick() -> dict:
            return snapshot_json(loop.snapshot(), loop_error=loop.error, with_frames=False)

        views = [tick()]
        source.read = flaky
        _until(lambda: loop.error is not None, 10.0)
        views.append(tick())
        assert views[0]["injecting"]["left"]["poke"] == 3
        assert "loop_error" in views[1]["safety"]
        for view in views:
            assert not _key_diffs(_serialised(LiveView, view), view)
    finally:
        loop.stop()


def test_every_model_says_what_it_is() -> None:
    """Each answer model has a docstring (it becomes the schema's description)."""
    from smi_console.server.schemas import (
        control,
        live,
        meta,
        models,
        record,
        status,
        train,
        trajectories,
        transfer,
    )

    for module in (control, live, meta, models, record, status, train, trajectories, transfer):
        for name, obj in vars(module).items():
            if (
                isinstance(obj, type)
                and issubclass(obj, BaseModel)
                and obj.__module__ == module.__name__
            ):
                assert (obj.__doc__ or "").strip(), f"{module.__name__}.{name}"
