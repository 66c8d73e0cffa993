"""Answers of the control routes: each says which command was queued for the live loop."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from smi_console.data.meta import PatchSide


class Queued(BaseModel):
    """A command without arguments was queued (it takes effect at the loop's next tick)."""

    queued: Literal["stop", "estop", "release", "reset"] = Field(
        description="stop: release the hand; estop / release: latch / release the e-stop; "
        "reset: the scene back to the home pose"
    )


class InjectQueued(BaseModel):
    """A motion was queued for the operator hand."""

    queued: Literal["inject"]
    motion: str = Field(description="the class slug played")
    sides: list[PatchSide] = Field(description="the patches it is played on")


class PokeQueued(BaseModel):
    """A short press on one cell was queued."""

    queued: Literal["poke"]
    patch: PatchSide
    cell: int = Field(description="cell index on the patch")


class TeleopQueued(BaseModel):
    """Teleoperation was switched (the e-stop, when latched, keeps it off)."""

    queued: Literal["teleop"]
    enabled: bool = Field(description="what was asked for")


class BaseLockQueued(BaseModel):
    """The base lock was switched (the tick's ``safety.base_locked`` shows it applied)."""

    queued: Literal["base-lock"]
    locked: bool = Field(description="what was asked for")
