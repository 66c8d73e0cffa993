"""The FastAPI app factory: routers per concern, errors as clear 4xx, token check, ``web/``.

``create_app(state)`` has no side effects beyond building the app: starting the live
loop, viser and uvicorn is :class:`smi_console.server.console.Console`'s job.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response
from fastapi.staticfiles import StaticFiles

from smi_console import __version__
from smi_console.errors import (
    ConfigError,
    InvalidFrameError,
    ModelError,
    SmiError,
    StateConflictError,
    StoreError,
    TrainingError,
    UnknownNameError,
)
from smi_console.paths import web_dir
from smi_console.server.auth import TokenGate
from smi_console.server.jobs import JobBusyError
from smi_console.server.origin import OriginGuard
from smi_console.server.recorder import RecordingBusyError
from smi_console.server.routers import (
    control,
    meta,
    models,
    record,
    stream,
    tasks,
    train,
    trajectories,
    transfer,
)
from smi_console.server.state import ConsoleState
from smi_console.server.viser_proxy import router as viser_router

log = logging.getLogger(__name__)

_NOT_FOUND_KINDS = ("trajectory", "id", "model version")


def _status_for(exc: SmiError) -> int:
    if isinstance(exc, JobBusyError | RecordingBusyError | StateConflictError):
        return 409
    if isinstance(exc, UnknownNameError):
        return 404 if any(k in exc.kind for k in _NOT_FOUND_KINDS) else 422
    if isinstance(exc, InvalidFrameError | ConfigError):
        return 422
    if isinstance(exc, StoreError | ModelError | TrainingError):
        return 400
    return 400


def create_app(state: ConsoleState) -> FastAPI:
    """Build the console's FastAPI app around ``state``.

    Args:
        state: the shared console state (loop, store, registry, jobs, token).
    """
    app = FastAPI(
        title="SMI Console",
        version=__version__,
        description="Operator console of the skin-machine interface: live loop, labelling, retrain.",
    )
    app.state.console = state

    @app.exception_handler(SmiError)
    async def smi_error(_: Request, exc: SmiError) -> JSONResponse:
        status = _status_for(exc)
        body: dict[str, object] = {"detail": str(exc)}
        if status == 422:  # the declared shape of every 422 (a value, not a field, was wrong)
            body["errors"] = []
        return JSONResponse(body, status_code=status)

    @app.exception_handler(RequestValidationError)
    async def bad_request(_: Request, exc: RequestValidationError) -> JSONResponse:
        # Never echo the raw input: it may be bytes (a JSON body sent as another content
        # type) or NaN/inf, which JSON cannot carry, and the answer would become a 500.
        errors = [
            {
                "loc": [str(x) for x in e.get("loc", ())],
                "msg": str(e.get("msg", "")),
                "type": str(e.get("type", "")),
            }
            for e in exc.errors()
        ]
        parts = [f"{'.'.join(x for x in e['loc'] if x != 'body')}: {e['msg']}" for e in errors]
        return JSONResponse({"detail": "; ".join(parts), "errors": errors}, status_code=422)

    @app.exception_handler(Exception)
    async def unexpected(_: Request, exc: Exception) -> JSONResponse:
        log.exception("unexpected error in a request handler")
        return JSONResponse(
            {"detail": f"internal error: {type(exc).__name__}: {exc}"}, status_code=500
        )

    app.add_middleware(TokenGate, expected=lambda: state.token)  # HTTP and websockets
    app.add_middleware(OriginGuard, bind_host=state.config.host)  # outermost: runs first

    for r in (meta, control, tasks, record, trajectories, transfer, train, models, stream):
        app.include_router(r.router)
    app.include_router(viser_router)

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        return Response(status_code=204)

    @app.get("/", include_in_schema=False)
    def index(request: Request) -> RedirectResponse:
        query = request.url.query  # keeps ?token= for the page's API calls and websockets
        return RedirectResponse("/web/index.html" + (f"?{query}" if query else ""))

    app.mount("/web", StaticFiles(directory=web_dir(), html=True), name="web")
    return app
