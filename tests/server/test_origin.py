"""Cross-origin and DNS-rebinding requests are refused; the console's own page is not."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from smi_console.server import ConsoleState, IdleLoop, ServerConfig, create_app
from smi_console.server.origin import check_request, host_name
from tests.server.conftest import LOCAL, LOCAL_WS

EVIL = {"origin": "http://evil.example"}


@pytest.mark.parametrize(
    ("header", "name"),
    [("127.0.0.1:8000", "127.0.0.1"), ("[::1]:8000", "::1"), ("[::1]", "::1"),
     ("localhost", "localhost"), ("Evil.Example:80", "evil.example")],
)  # fmt: skip
def test_host_name_drops_the_port(header: str, name: str) -> None:
    assert host_name(header) == name


@pytest.mark.parametrize("host", ["127.0.0.1:8000", "localhost:1", "[::1]:8000", "localhost"])
def test_loopback_host_values_pass(host: str) -> None:
    assert check_request("127.0.0.1", "POST", {"host": host}) is None


def test_a_rebound_name_is_refused_on_loopback_only() -> None:
    refused = check_request("127.0.0.1", "GET", {"host": "evil.example:8000"})
    assert refused is not None and refused[0] == 400 and "localhost" in refused[1]
    assert check_request("0.0.0.0", "GET", {"host": "robot.lab:8000"}) is None  # token mode


def test_safe_methods_need_no_origin_check() -> None:
    assert check_request("127.0.0.1", "GET", {"host": "127.0.0.1:8000", **EVIL}) is None


def test_null_and_other_scheme_origins_are_refused() -> None:
    for origin in ("null", "file://", "chrome-extension://abc"):
        r = check_request("127.0.0.1", "POST", {"host": "127.0.0.1:8000", "origin": origin})
        assert r is not None and r[0] == 403, origin


@pytest.fixture
def local(console_state: ConsoleState) -> TestClient:
    with TestClient(create_app(console_state), base_url=LOCAL) as c:
        yield c


def test_a_post_from_another_origin_is_403_and_does_nothing(
    local: TestClient, console_state: ConsoleState
) -> None:
    r = local.post("/api/estop", headers=EVIL)
    assert r.status_code == 403 and "evil.example" in r.json()["detail"]
    r = local.patch("/api/trajectories/1", json={"label": "push"}, headers=EVIL)
    assert r.status_code == 403
    import time

    time.sleep(0.1)
    assert console_state.loop.snapshot().safety.estop is False


def test_the_consoles_own_origin_and_scripts_without_origin_pass(local: TestClient) -> None:
    assert local.post("/api/teleop", json={"enabled": True}, headers={"origin": LOCAL}).is_success
    assert local.post("/api/teleop", json={"enabled": True}).is_success  # curl sends no Origin
    assert local.get("/api/status", headers=EVIL).status_code == 200  # reads are not changed


def test_a_foreign_host_header_is_refused(local: TestClient) -> None:
    for path in ("/api/status", "/web/index.html", "/openapi.json"):
        assert local.get(path, headers={"host": "evil.example"}).status_code == 400, path
    assert local.post("/api/estop", headers={"host": "evil.example:8000"}).status_code == 400


@pytest.mark.parametrize("path", ["/api/stream", "/viser/ws"])
def test_websockets_from_another_origin_or_host_are_refused(local: TestClient, path: str) -> None:
    for headers in (EVIL, {"host": "evil.example"}):
        with pytest.raises(WebSocketDisconnect) as exc:
            with local.websocket_connect(LOCAL_WS + path, headers=headers) as ws:
                ws.receive_json()
        assert exc.value.code == 4403, headers


def test_the_stream_accepts_its_own_origin(local: TestClient) -> None:
    with local.websocket_connect(LOCAL_WS + "/api/stream", headers={"origin": LOCAL}) as ws:
        assert "seq" in ws.receive_json()


def test_a_token_console_checks_origin_but_not_host() -> None:
    loop = IdleLoop()
    state = ConsoleState(ServerConfig(host="0.0.0.0", token="t" * 20, viser=False), loop)
    c = TestClient(create_app(state), base_url="http://robot.lab:8000")
    tok = {"x-smi-token": "t" * 20}
    assert c.get("/api/status", headers=tok).status_code == 200
    assert c.post("/api/estop", headers={**tok, **EVIL}).status_code == 403
