"""The console API in-process: every action, its errors, and the store staying intact."""

from __future__ import annotations

import time

import numpy as np
from fastapi.testclient import TestClient

from smi_console.classes import CLASS_SLUGS
from smi_console.server import ConsoleState
from smi_console.skin.frame import FRAME_WIDTH, TRAJECTORY_STEPS
from tests.server.conftest import LOCAL, LOCAL_WS, tiny_model


def _wait_frames(state: ConsoleState, n: int = TRAJECTORY_STEPS, timeout: float = 10.0) -> None:
    t0 = time.monotonic()
    while len(state.loop.history(n)) < n:
        assert time.monotonic() - t0 < timeout, "the idle loop did not tick"
        time.sleep(0.05)


def test_status_reports_a_ticking_loop_and_what_is_available(client: TestClient) -> None:
    a = client.get("/api/status").json()
    time.sleep(0.1)
    b = client.get("/api/status").json()
    assert b["seq"] > a["seq"]
    assert b["available"] == {"store": True, "models": True, "training": False}
    assert b["safety"]["estop"] is False


def test_meta_and_layout_describe_17_classes_and_two_43_cell_patches(client: TestClient) -> None:
    meta = client.get("/api/meta").json()
    assert meta["classes"] == list(CLASS_SLUGS)
    assert len(meta["commands"]) == 8
    lay = client.get("/api/layout").json()
    left, right = np.array(lay["left"]), np.array(lay["right"])
    assert left.shape == right.shape == (43, 2)
    np.testing.assert_allclose(left[:, 0], -right[:, 0])  # mirrored cell order
    np.testing.assert_allclose(left[:, 1], right[:, 1])


def test_inject_rejects_an_unknown_class_listing_the_valid_ones(client: TestClient) -> None:
    r = client.post("/api/inject", json={"motion": "wave"})
    assert r.status_code == 422
    assert "wave" in r.json()["detail"] and "torque-left" in r.json()["detail"]


def test_inject_rejects_out_of_range_force_and_bad_patch(client: TestClient) -> None:
    r = client.post("/api/inject", json={"motion": "push", "force": 50})
    assert r.status_code == 422 and "force" in r.json()["detail"]
    r = client.post("/api/inject", json={"motion": "push", "patch": "middle"})
    assert r.status_code == 422 and "patch" in r.json()["detail"]
    r = client.post("/api/poke", json={"patch": "left", "cell": 43})
    assert r.status_code == 422 and "cell" in r.json()["detail"]


def test_inject_reaches_the_loop(client: TestClient, console_state: ConsoleState) -> None:
    r = client.post("/api/inject", json={"motion": "push", "patch": "both", "hold": True})
    assert r.json()["sides"] == ["left", "right"]
    time.sleep(0.1)
    touching = console_state.loop.snapshot().source.injecting
    assert {s: p.motion for s, p in touching.items()} == {"left": "push", "right": "push"}
    assert client.get("/api/status").json()["injecting"]["left"]["until"] is None  # held
    client.post("/api/inject/stop")
    time.sleep(0.1)
    assert console_state.loop.snapshot().source.injecting is None


def test_estop_latches_until_released_and_blocks_teleop(client: TestClient) -> None:
    client.post("/api/teleop", json={"enabled": True})
    client.post("/api/estop")
    time.sleep(0.1)
    s = client.get("/api/status").json()["safety"]
    assert s["estop"] is True and s["teleop"] is False
    client.post("/api/teleop", json={"enabled": True})
    time.sleep(0.1)
    assert client.get("/api/status").json()["safety"]["teleop"] is False
    client.post("/api/estop/release")
    client.post("/api/teleop", json={"enabled": True})
    time.sleep(0.1)
    s = client.get("/api/status").json()["safety"]
    assert s["estop"] is False and s["teleop"] is True


def test_the_base_lock_reaches_the_loop_and_shows_in_the_tick(client: TestClient) -> None:
    assert client.get("/api/status").json()["safety"]["base_locked"] is False
    r = client.post("/api/base-lock", json={"locked": True})
    assert r.json() == {"queued": "base-lock", "locked": True}
    time.sleep(0.1)
    assert client.get("/api/status").json()["safety"]["base_locked"] is True
    client.post("/api/base-lock", json={"locked": False})
    time.sleep(0.1)
    assert client.get("/api/status").json()["safety"]["base_locked"] is False
    r = client.post("/api/base-lock", json={"locked": "maybe"})
    assert r.status_code == 422


def test_that_was_wrong_saves_the_last_375_frames_relabelled(
    client: TestClient, console_state: ConsoleState
) -> None:
    _wait_frames(console_state)
    r = client.post("/api/record/wrong", json={"label": "pull", "patch": "both"})
    assert r.status_code == 200, r.text
    ids = r.json()["ids"]
    assert len(ids) == 2
    items = client.get("/api/trajectories", params={"tag": "correction"}).json()["items"]
    assert sorted(i["id"] for i in items) == sorted(ids)
    assert {i["label"] for i in items} == {"pull"} and {i["side"] for i in items} == {
        "left",
        "right",
    }
    t = client.get(f"/api/trajectories/{ids[0]}").json()
    assert (t["steps"], t["width"]) == (TRAJECTORY_STEPS, FRAME_WIDTH)


def test_record_without_label_or_injection_is_a_400(client: TestClient) -> None:
    r = client.post("/api/record", json={})
    assert r.status_code == 400 and "label" in r.json()["detail"]


def test_record_labels_with_the_injected_motion_and_refuses_a_second_one(
    client: TestClient, console_state: ConsoleState
) -> None:
    client.post("/api/inject", json={"motion": "grab-left", "patch": "left"})
    r = client.post("/api/record", json={})
    assert r.status_code == 200 and r.json()["label"] == "grab-left"
    assert client.post("/api/record", json={"label": "push"}).status_code == 409
    t0 = time.monotonic()
    while not (console_state.recording or {}).get("finished"):
        assert time.monotonic() - t0 < 15
        time.sleep(0.1)
    assert "error" not in console_state.recording
    items = client.get("/api/trajectories", params={"label": "grab-left"}).json()["items"]
    assert len(items) == 1 and items[0]["side"] == "left" and items[0]["source"] == "recorded"


def _one(client: TestClient, console_state: ConsoleState) -> int:
    _wait_frames(console_state)
    return client.post("/api/record/wrong", json={"label": "push", "patch": "right"}).json()["ids"][
        0
    ]


def test_relabel_tag_delete_and_undo(client: TestClient, console_state: ConsoleState) -> None:
    tid = _one(client, console_state)
    r = client.patch(f"/api/trajectories/{tid}", json={"label": "pull", "add_tags": ["good"]})
    assert r.json()["label"] == "pull" and "good" in r.json()["tags"]
    assert client.delete(f"/api/trajectories/{tid}").status_code == 200
    assert client.get("/api/trajectories").json()["total"] == 0
    assert client.get("/api/trajectories", params={"include_deleted": True}).json()["total"] == 1
    assert client.post("/api/trajectories/undo").json() == {"op": "delete", "id": tid}
    assert client.get("/api/trajectories").json()["items"][0]["label"] == "pull"
    counts = client.get("/api/counts").json()
    assert counts["counts"][CLASS_SLUGS.index("pull")] == 1 and sum(counts["counts"]) == 1


def test_bad_edits_are_rejected_and_change_nothing(
    client: TestClient, console_state: ConsoleState
) -> None:
    tid = _one(client, console_state)
    before = client.get("/api/trajectories").json()
    r = client.patch(f"/api/trajectories/{tid}", json={"label": "jump"})
    assert r.status_code == 422 and "jump" in r.json()["detail"]
    assert client.patch("/api/trajectories/9999", json={"label": "pull"}).status_code == 404
    assert client.delete("/api/trajectories/9999").status_code == 404
    assert client.get("/api/trajectories/abc").status_code == 422
    assert client.get("/api/trajectories", params={"label": "jump"}).status_code == 422
    assert client.get("/api/trajectories").json() == before


def test_a_rejected_patch_changes_nothing_and_leaves_no_undo_entry(
    client: TestClient, console_state: ConsoleState
) -> None:
    tid = _one(client, console_state)
    before = client.get("/api/trajectories").json()
    r = client.patch(f"/api/trajectories/{tid}", json={"label": "pull", "remove_tags": ["nope"]})
    assert r.status_code == 404 and "nope" in r.json()["detail"]
    r = client.patch(f"/api/trajectories/{tid}", json={"label": "pull", "add_tags": ["a,b"]})
    assert r.status_code == 400 and "comma" in r.json()["detail"]
    assert client.get("/api/trajectories").json() == before
    history = console_state.dataset.call(lambda s: s.history())
    assert history == [], history


def test_one_patch_is_one_undo_step(client: TestClient, console_state: ConsoleState) -> None:
    tid = _one(client, console_state)
    client.patch(f"/api/trajectories/{tid}", json={"add_tags": ["keep"]})
    r = client.patch(
        f"/api/trajectories/{tid}",
        json={"label": "pull", "add_tags": ["new"], "remove_tags": ["keep"]},
    )
    assert r.json()["label"] == "pull" and r.json()["tags"] == ["correction", "new"]
    assert client.post("/api/trajectories/undo").json()["id"] == tid
    rec = client.get(f"/api/trajectories/{tid}").json()["record"]
    assert rec["label"] == "push" and rec["tags"] == ["correction", "keep"]
    client.post("/api/trajectories/undo")
    assert client.get(f"/api/trajectories/{tid}").json()["record"]["tags"] == ["correction"]


def test_export_then_import_into_the_same_store_adds_nothing_twice(
    client: TestClient, console_state: ConsoleState
) -> None:
    """Importing the store's own export used to double the data (issue 16)."""
    _one(client, console_state)
    blob = client.get("/api/export").content
    assert blob[:2] == b"PK"  # a zip (.npz)
    console_state.config = type(console_state.config)(port=0, viser=False)  # default upload limit
    r = client.post("/api/import", content=blob)
    assert r.status_code == 200, r.text
    assert r.json()["imported"] == 0
    items = client.get("/api/trajectories").json()["items"]
    assert [i["source"] for i in items] == ["recorded"]


def test_oversized_and_corrupt_uploads_are_refused_without_touching_the_store(
    client: TestClient, console_state: ConsoleState
) -> None:
    _one(client, console_state)
    before = client.get("/api/trajectories").json()
    r = client.post("/api/import", content=b"x" * (65 * 1024))
    assert r.status_code == 413 and "limit" in r.json()["detail"]
    r = client.post("/api/import", content=b"PK\x03\x04 not really a zip")
    assert 400 <= r.status_code < 500
    # the message names the upload, not the server's temporary file
    assert "the uploaded file" in r.json()["detail"] and "smi-import-" not in r.json()["detail"]
    assert client.post("/api/import", content=b"").status_code == 400
    assert client.get("/api/trajectories").json() == before


def test_models_list_activate_and_rollback(
    client: TestClient, console_state: ConsoleState, tmp_path
) -> None:
    assert client.get("/api/models").json() == {"active": None, "items": []}
    assert client.post("/api/models/v0009/activate").status_code == 404
    assert client.post("/api/models/rollback").status_code == 400
    reg = console_state.registry
    for k in range(2):
        reg.add(tiny_model(tmp_path / f"m{k}", seed=k), copy=True, metrics={"acc": 0.5 + k / 10})
    assert client.post("/api/models/v0002/activate").json()["version"] == "v0002"
    time.sleep(0.1)
    assert console_state.loop.snapshot().model == "v0002"
    assert client.post("/api/models/rollback").json()["version"] == "v0001"
    listing = client.get("/api/models").json()
    assert listing["active"] == "v0001" and [v["version"] for v in listing["items"]] == [
        "v0002",
        "v0001",
    ]


def test_a_model_that_does_not_load_is_never_active(
    client: TestClient, console_state: ConsoleState, tmp_path
) -> None:
    reg = console_state.registry
    reg.add(tiny_model(tmp_path / "good"), copy=True)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "model.json").write_text("{}")
    reg.add(bad, copy=True)
    assert client.post("/api/models/v0001/activate").status_code == 200
    revs = client.get("/api/status").json()["revs"]["models"]
    r = client.post("/api/models/v0002/activate")
    assert r.status_code == 400 and "did not load" in r.json()["detail"]
    time.sleep(0.1)
    assert reg.active().version == "v0001"
    assert client.get("/api/models").json()["active"] == "v0001"
    assert console_state.loop.snapshot().model == "v0001"
    assert client.get("/api/status").json()["revs"]["models"] == revs


def test_training_is_a_503_when_the_console_has_no_job_runner(client: TestClient) -> None:
    r = client.post("/api/train", json={"epochs": 1})
    assert r.status_code == 503 and "training" in r.json()["detail"]


def test_suggestions_rank_classes_by_confusion_and_scarcity(
    client: TestClient, console_state
) -> None:
    from smi_console.server.suggest import suggestions

    conf = np.eye(17) * 10
    conf[3, 3], conf[3, 5] = 2, 8
    per_class = [1.0] * 17
    per_class[3] = 0.2
    counts = {c: 10 for c in CLASS_SLUGS}
    top = suggestions({"per_class": per_class, "confusion": conf.tolist()}, counts)
    assert top[0]["class"] == CLASS_SLUGS[3] and CLASS_SLUGS[5] in top[0]["why"]
    counts[CLASS_SLUGS[7]] = 1
    top = suggestions(None, counts)
    assert [t["class"] for t in top] == [CLASS_SLUGS[7]]


def test_stream_sends_at_least_20_messages_a_second(client: TestClient) -> None:
    with client.websocket_connect(LOCAL_WS + "/api/stream") as ws:
        first = ws.receive_json()
        t0 = time.monotonic()
        n = 0
        while time.monotonic() - t0 < 2.0:
            msg = ws.receive_json()
            n += 1
    assert n >= 40  # 25 Hz by deadlines; 20 Hz is the floor the issue asks for
    assert {"probs", "commands", "safety", "frames", "revs"} <= set(first)
    assert msg["seq"] > first["seq"]


def test_two_tabs_see_the_same_state_and_each_others_actions(client: TestClient) -> None:
    with (
        client.websocket_connect(LOCAL_WS + "/api/stream") as a,
        client.websocket_connect(LOCAL_WS + "/api/stream") as b,
    ):
        a.receive_json()
        b.receive_json()
        client.post("/api/estop")

        def latched(ws) -> dict:
            for _ in range(50):
                m = ws.receive_json()
                if m["safety"]["estop"]:
                    return m
            raise AssertionError("the e-stop never reached this tab")

        ma, mb = latched(a), latched(b)
        assert ma["revs"] == mb["revs"]


def test_activation_loads_the_model_before_the_loop_sees_it(tmp_path) -> None:
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.control import commands
    from smi_console.server import IdleLoop, ModelRegistry, ServerConfig, create_app, live

    class SeenLoop(IdleLoop):
        def __init__(self) -> None:
            super().__init__()
            self.seen: list = []

        def submit(self, command) -> None:
            self.seen.append(command)
            super().submit(command)

    loop = SeenLoop()
    reg = ModelRegistry(tmp_path / "models")
    reg.add(tiny_model(tmp_path / "m"), copy=True)
    state = ConsoleState(ServerConfig(port=0, viser=False), loop, registry=reg)
    with TestClient(create_app(state), base_url=LOCAL) as c:
        assert c.post("/api/models/v0001/activate").status_code == 200
    (cmd,) = [s for s in loop.seen if isinstance(s, live.SwapModel)]
    assert isinstance(cmd.classifier, StreamingClassifier) and cmd.name == "v0001"
    intent = cmd  # the control loop receives this very intent: nothing left to load
    assert isinstance(intent, commands.SwapModel)
    assert intent.classifier is cmd.classifier and intent.name == "v0001"


def test_out_of_range_trajectory_ids_are_422_not_500(client: TestClient) -> None:
    for tid in (0, -1, 2**63, 10**30):
        for method in ("GET", "PATCH", "DELETE"):
            r = client.request(method, f"/api/trajectories/{tid}", json={"label": "push"})
            assert r.status_code == 422, (method, tid, r.text)
    assert client.get(f"/api/trajectories/{2**63 - 1}").status_code == 404


def test_suggestions_skip_classes_without_a_validation_acc(client: TestClient) -> None:
    from smi_console.server.suggest import suggestions

    per_class: list = [1.0] * 17
    per_class[2], per_class[4], per_class[6] = None, float("nan"), 0.4
    counts = {c: 10 for c in CLASS_SLUGS}
    counts[CLASS_SLUGS[4]] = 0
    top = suggestions({"per_class": per_class}, counts)
    assert [t["class"] for t in top] == [CLASS_SLUGS[6], CLASS_SLUGS[4]]
    assert all(np.isfinite(t["score"]) for t in top)
    assert "no validation ACC" in top[1]["why"] and "only 0" in top[1]["why"]
    r = client.get("/api/suggestions")
    assert r.status_code == 200


def test_the_root_redirect_keeps_the_token(client: TestClient) -> None:
    r = client.get("/?token=abc", follow_redirects=False)
    assert r.status_code in (302, 307) and r.headers["location"] == "/web/index.html?token=abc"
    assert client.get("/", follow_redirects=False).headers["location"] == "/web/index.html"


def test_view_modality_is_shared_and_checked(
    client: TestClient, console_state: ConsoleState
) -> None:
    assert client.get("/api/status").json()["view"] == {"modality": "force"}
    r = client.put("/api/view", json={"modality": "proximity"})
    assert r.status_code == 200 and console_state.heat_modality == "proximity"
    assert client.get("/api/status").json()["view"] == {"modality": "proximity"}
    r = client.put("/api/view", json={"modality": "sound"})
    assert r.status_code == 422 and "combined" in r.json()["detail"]  # lists the valid ones
    assert console_state.heat_modality == "proximity"
    with client.websocket_connect(LOCAL_WS + "/api/stream") as ws:
        assert ws.receive_json()["view"]["modality"] == "proximity"


def test_bodies_json_cannot_echo_get_a_422_not_a_500(client: TestClient) -> None:
    """A JSON body sent as text/plain, and NaN or inf in a body, are the client's errors:
    the 422 handler used to echo the raw input (bytes, NaN) and fail with a 500."""
    for path in ("/api/inject", "/api/poke", "/api/record", "/api/teleop", "/api/train"):
        r = client.post(path, content=b'{"motion": "push"}', headers={"content-type": "text/plain"})
        assert r.status_code == 422, (path, r.status_code, r.text)
        assert r.json()["detail"]
    for body in (b'{"motion": "push", "force": NaN}', b'{"motion": "push", "force": Infinity}'):
        r = client.post("/api/inject", content=body, headers={"content-type": "application/json"})
        assert r.status_code == 422, r.text
        assert "force" in r.json()["detail"]


def test_unknown_fields_and_coerced_types_are_refused_naming_them(client: TestClient) -> None:
    """`{"cell": false}` and `{"enabled": 0}` used to be coerced and accepted, and unknown
    fields were ignored (a PATCH `{"bogus": 1}` answered 200)."""
    r = client.post("/api/poke", json={"patch": "left", "cell": False})
    assert r.status_code == 422 and "cell" in r.json()["detail"]
    r = client.post("/api/teleop", json={"enabled": 0})
    assert r.status_code == 422 and "enabled" in r.json()["detail"]
    r = client.post("/api/inject", json={"motion": "push", "bogus": 1})
    assert r.status_code == 422 and "bogus" in r.json()["detail"]
    r = client.patch("/api/trajectories/1", json={"bogus": 1})
    assert r.status_code == 422 and "bogus" in r.json()["detail"]
    r = client.post("/api/inject", json={"motion": "push", "force": 1})  # an int is a number
    assert r.status_code == 200, r.text


def test_conflicts_are_409_by_their_type_whatever_the_message(
    client: TestClient, console_state: ConsoleState
) -> None:
    """Deleting a deleted trajectory and restoring a live one are both conflicts with the
    store's state (the status used to depend on the word "already" in the message)."""
    _one(client, console_state)
    tid = client.get("/api/trajectories").json()["items"][0]["id"]
    assert client.delete(f"/api/trajectories/{tid}").status_code == 200
    assert client.delete(f"/api/trajectories/{tid}").status_code == 409
    r = client.patch(f"/api/trajectories/{tid}", json={"label": "pull"})
    assert r.status_code == 409 and "deleted" in r.json()["detail"]


def test_the_schema_declares_the_errors_the_api_gives_and_they_match(
    client: TestClient, console_state: ConsoleState
) -> None:
    """400/404/409/422/503 were undeclared, and the declared 422 said `detail` is an array
    where the API sends one line (issue 16)."""
    from smi_console.server.routers.errors import ErrorBody, ValidationErrorBody

    doc = client.get("/openapi.json").json()
    for path, ops in doc["paths"].items():
        if not path.startswith("/api/") or path == "/api/stream":
            continue
        for method, op in ops.items():
            assert {"400", "404", "409", "422", "503"} <= set(op["responses"]), (method, path)
    assert "HTTPValidationError" not in doc["components"]["schemas"]
    r = client.post("/api/inject", json={"motion": "push", "force": 50})
    ValidationErrorBody.model_validate(r.json())
    r = client.get("/api/trajectories/9999")
    assert r.status_code == 404
    ErrorBody.model_validate(r.json())


def test_the_list_marks_recordings_new_since_the_active_model(
    client: TestClient, console_state: ConsoleState, tmp_path
) -> None:
    from smi_console.data.trained import write_trained
    from tests.server.conftest import learnable_trajectories

    ds = console_state.dataset
    ds.call(lambda s: s.append_many(learnable_trajectories(("push", "pull"), 2)))
    items = client.get("/api/trajectories").json()["items"]
    assert all(it["new"] is None for it in items)  # no active model: unknown
    model = tiny_model(tmp_path / "m")
    known = [it for it in items if it["label"] == "push"]
    write_trained(model, [it["key"] for it in known[:1]], [it["key"] for it in known[1:]])
    reg = console_state.registry
    reg.activate(reg.add(model, copy=True).version)
    items = client.get("/api/trajectories").json()["items"]
    assert {it["id"]: it["new"] for it in items} == {
        it["id"]: it["label"] != "push" for it in items
    }
    assert len({it["key"] for it in items}) == 4 and all(len(it["key"]) == 16 for it in items)
    listing = client.get("/api/trajectories", params={"limit": 1}).json()
    assert listing["total"] == 4 and len(listing["items"]) == 1


def test_inject_accepts_the_consoles_own_operator(
    client: TestClient, console_state: ConsoleState
) -> None:
    body = {"motion": "push", "operator": "erin"}
    r = client.post("/api/inject", json=body)
    assert r.status_code == 422 and "erin" in r.json()["detail"]
    console_state.operator = "erin"  # serve --operator docs/operators/erin.toml
    assert client.post("/api/inject", json=body).status_code == 200
    assert client.get("/api/meta").json()["operators"][0] == "erin"
