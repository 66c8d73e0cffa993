"""A real uvicorn server on a free loopback port: serves, streams, stops and frees its port."""

from __future__ import annotations

import json
import socket
import threading
import time
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from smi_console.errors import ConfigError
from smi_console.server import ConsoleState, IdleLoop, ModelRegistry, ServerConfig
from smi_console.server.console import Console
from smi_console.server.dataset import Dataset


def _port_free(port: int) -> bool:
    """Nothing listens on ``port`` and a new server could bind it (as servers do, REUSEADDR)."""
    with socket.socket() as c:
        if c.connect_ex(("127.0.0.1", port)) == 0:
            return False
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _listening(port: int) -> set[str]:
    """Local IPv4 addresses with a socket listening on ``port`` (from /proc/net/tcp)."""
    out = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        addr, p = local.split(":")
        if state == "0A" and int(p, 16) == port:  # 0A: LISTEN
            out.add(socket.inet_ntoa(bytes.fromhex(addr)[::-1]))
    return out


def test_real_server_serves_streams_and_stops_cleanly(tmp_path: Path) -> None:
    threads_before = {t.name for t in threading.enumerate()}
    state = ConsoleState(
        ServerConfig(port=0, viser=False),
        IdleLoop(),
        dataset=Dataset(tmp_path / "data"),
        registry=ModelRegistry(tmp_path / "models"),
    )
    console = Console(state)
    url = console.start()
    port = console.port
    try:
        assert url == f"http://127.0.0.1:{port}/"
        r = httpx.get(url + "api/status", timeout=5)
        assert r.status_code == 200 and r.json()["safety"]["estop"] is False
        page = httpx.get(url, follow_redirects=True, timeout=5)
        assert page.status_code == 200 and "SMI Console" in page.text
        assert httpx.get(url + "web/js/app.js", timeout=5).status_code == 200
        assert httpx.get(url + "openapi.json", timeout=5).json()["info"]["title"] == "SMI Console"
        httpx.post(url + "api/estop", timeout=5)
        with connect(f"ws://127.0.0.1:{port}/api/stream") as ws:
            t0 = time.monotonic()
            while True:
                msg = json.loads(ws.recv(timeout=5))
                if msg["safety"]["estop"]:
                    break
                assert time.monotonic() - t0 < 5
    finally:
        console.stop()
    assert _port_free(port)
    time.sleep(0.2)
    left = {t.name for t in threading.enumerate() if t.is_alive()} - threads_before
    assert not {n for n in left if n.startswith("smi-")}, left


def test_console_with_viser_serves_the_3d_view_and_stops(tmp_path: Path) -> None:
    import mujoco
    import viser
    from websockets.exceptions import ConnectionClosed, InvalidStatus

    from smi_console.server.viser_scene import SceneView
    from smi_console.sim.scene import Scene, SceneConfig

    model = Scene(SceneConfig(kind="robot")).model
    loop = IdleLoop()
    state = ConsoleState(ServerConfig(port=0, view_fps=24), loop)
    view = SceneView(model, loop)
    console = Console(state, scene_view=view)
    console.start()
    vport = view.port
    try:
        # loopback too: viser itself is reachable on loopback only, the page via the relay
        assert state.viser_url == "/viser/"
        assert _listening(vport) == {"127.0.0.1"}
        page = httpx.get(console.url + "viser/", timeout=5)
        assert page.status_code == 200
        assert '<script data-smi-fps-cap="24">' in page.text
        assert page.text.index("data-smi-fps-cap") < page.text.index("<script data-p=")
        status = httpx.get(console.url + "api/status", timeout=5).json()
        assert status["viser_url"] == "/viser/"
        proto = [f"viser-v{viser.__version__}"]
        with connect(f"ws://127.0.0.1:{console.port}/viser/ws", subprotocols=proto) as ws:
            assert isinstance(ws.recv(timeout=10), bytes)  # viser's scene messages, relayed
        evil = {"Origin": "http://evil.example:8000"}
        with pytest.raises((InvalidStatus, ConnectionClosed)):  # another site cannot open it
            with connect(
                f"ws://127.0.0.1:{console.port}/viser/ws",
                subprotocols=proto,
                additional_headers=evil,
            ) as ws:
                ws.recv(timeout=5)
        assert set(view._heat) == {"left", "right"}
        assert len(view._bodies) == model.nbody - 1
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso") > 0
    finally:
        console.stop()
    assert _port_free(vport) and _port_free(console.port)


def test_the_frame_rate_cap_is_optional() -> None:
    from smi_console.server.viser_proxy import client_html

    assert "data-smi-fps-cap" not in client_html(0)
    assert '<script data-smi-fps-cap="30">' in client_html(30)
    with pytest.raises(ConfigError, match="view_fps"):
        ServerConfig(view_fps=-1)


def test_with_a_token_viser_is_loopback_only_and_relayed_behind_the_token(tmp_path: Path) -> None:
    import viser
    from websockets.exceptions import ConnectionClosed, InvalidStatus

    from smi_console.server.viser_scene import SceneView
    from smi_console.sim.scene import Scene, SceneConfig

    token = "k" * 20
    loop = IdleLoop()
    state = ConsoleState(ServerConfig(host="0.0.0.0", port=0, token=token), loop)
    view = SceneView(Scene(SceneConfig(kind="robot")).model, loop)
    console = Console(state, scene_view=view)
    console.start()
    base = f"http://127.0.0.1:{console.port}"
    try:
        assert state.viser_url == "/viser/"
        assert _listening(view.port) == {"127.0.0.1"}  # viser: loopback only
        assert _listening(console.port) == {"0.0.0.0"}  # the console: every interface
        assert httpx.get(base + "/viser/", timeout=5).status_code == 401
        page = httpx.get(base + "/viser/", params={"token": token}, timeout=5)
        assert page.status_code == 200 and "<html" in page.text.lower()
        ws_url = f"ws://127.0.0.1:{console.port}/viser/ws"
        proto = [f"viser-v{viser.__version__}"]
        with connect(ws_url + f"?token={token}", subprotocols=proto) as ws:
            assert isinstance(ws.recv(timeout=10), bytes)  # viser's scene messages
        with pytest.raises((InvalidStatus, ConnectionClosed)):  # refused before accept
            with connect(ws_url, subprotocols=proto) as ws:
                ws.recv(timeout=5)
    finally:
        console.stop()


def test_the_console_threads_ask_for_their_priority_and_the_caller_keeps_its_own() -> None:
    import os

    me = threading.get_native_id()
    own = os.getpriority(os.PRIO_PROCESS, me)
    wanted = min(19, own + 2)  # raising niceness needs no privilege
    console = Console(ConsoleState(ServerConfig(port=0, viser=False, priority=wanted), IdleLoop()))
    console.start()
    try:
        assert console.niceness == wanted
        http = next(t for t in threading.enumerate() if t.name == "smi-uvicorn")
        assert os.getpriority(os.PRIO_PROCESS, http.native_id) == wanted
        assert os.getpriority(os.PRIO_PROCESS, me) == own
    finally:
        console.stop()
