"""The base of every request body: what a client sends is taken as it is, or refused."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Body(BaseModel):
    """A request body. Unknown fields and values of another type (``false`` for a cell
    number, ``0`` for a switch) get a 422 that names them, instead of being ignored or
    coerced."""

    model_config = ConfigDict(extra="forbid", strict=True)
