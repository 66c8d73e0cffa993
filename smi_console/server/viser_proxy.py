"""viser behind the console's token: its client page and websocket through FastAPI.

viser has no access control, so when the console binds a non-loopback address viser
binds loopback only and the browser reaches it through ``/viser/`` (the client page) and
``/viser/ws`` (a websocket relay), both checked against the token like every request.
"""

from __future__ import annotations

import asyncio
from functools import cache
from pathlib import Path

from fastapi import APIRouter, WebSocket
from fastapi.responses import HTMLResponse

from smi_console.server.auth import token_ok

router = APIRouter(tags=["3d view"])


@cache
def _client_html() -> str:
    import viser

    return (Path(viser.__file__).parent / "client" / "build" / "index.html").read_text()


@router.get("/viser/", include_in_schema=False)
def viser_client() -> HTMLResponse:
    """viser's web client (pass ``?websocket=ws://HOST/viser/ws``)."""
    return HTMLResponse(_client_html())


@router.websocket("/viser/ws")
async def viser_relay(ws: WebSocket) -> None:
    """Relay messages between the browser and the loopback viser server."""
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosed

    state = ws.app.state.console
    if not token_ok(state.token, query=ws.query_params, headers=ws.headers, cookies=ws.cookies):
        await ws.close(code=4401, reason="access token required")
        return
    port = getattr(state, "viser_port", None)
    if port is None:
        await ws.close(code=4404, reason="the 3D view is not running")
        return
    offered = list(ws.scope.get("subprotocols") or [])
    proto = next((p for p in offered if p.startswith("viser-v")), None)
    async with connect(
        f"ws://127.0.0.1:{port}", subprotocols=[proto] if proto else None, max_size=None,
        compression=None,
    ) as upstream:  # fmt: skip
        await ws.accept(subprotocol=proto)

        async def down() -> None:
            async for msg in upstream:
                if isinstance(msg, bytes):
                    await ws.send_bytes(msg)
                else:
                    await ws.send_text(msg)

        async def up() -> None:
            while True:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    return
                data = msg.get("bytes") if msg.get("bytes") is not None else msg.get("text")
                await upstream.send(data)

        tasks = [asyncio.create_task(down()), asyncio.create_task(up())]
        try:
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        except (ConnectionClosed, RuntimeError):
            pass
        finally:
            for t in tasks:
                t.cancel()
