"""Shared helpers of the routers: the state, 4xx errors with clear messages."""

from __future__ import annotations

from fastapi import HTTPException, Request

from smi_console.classes import CLASS_SLUGS
from smi_console.errors import UnknownNameError
from smi_console.server.state import ConsoleState


def get_state(request: Request) -> ConsoleState:
    """The console state the app was created with."""
    return request.app.state.console


def check_class(slug: str) -> str:
    """``slug`` if it is one of the 17 classes, else a 422 listing them."""
    if slug not in CLASS_SLUGS:
        raise UnknownNameError("contact-motion class", slug, CLASS_SLUGS)
    return slug


def check_operator(name: str, console_operator: str = "default") -> str:
    """``name`` if it is a built-in operator profile, "default" or the console's own
    operator (``serve --operator``), else a 422 listing them (the API takes no profile
    files: a client must not make the server read a path)."""
    from smi_console.sim.operators import OPERATOR_NAMES

    valid = dict.fromkeys(("default", console_operator, *OPERATOR_NAMES))
    if name not in valid:
        raise UnknownNameError("operator", name, tuple(valid))
    return name


def need(obj: object, what: str) -> None:
    """503 when a part of the console is not available."""
    if obj is None:
        raise HTTPException(503, f"{what} is not available in this console")
