"""The error answers every route can give, declared so the API's schema says what it does.

Every error body carries a one-line ``detail`` that says what was wrong and what to do;
a 422 also lists the offending fields (``errors``). The status comes from the error's
type (see ``app._status_for``).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel


class ErrorBody(BaseModel):
    """An error: one line saying what was wrong and what to do."""

    detail: str


class FieldError(BaseModel):
    """One field of a request that was refused."""

    loc: list[str]
    msg: str
    type: str


class ValidationErrorBody(BaseModel):
    """A refused request: the one-line summary and every offending field."""

    detail: str
    errors: list[FieldError]


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    400: {"model": ErrorBody, "description": "the request cannot be done as asked"},
    404: {"model": ErrorBody, "description": "no such trajectory, model version or name"},
    409: {"model": ErrorBody, "description": "it conflicts with the current state (busy, deleted)"},
    422: {"model": ValidationErrorBody, "description": "a field is missing, unknown or invalid"},
    503: {"model": ErrorBody, "description": "that part of the console is not available here"},
}
