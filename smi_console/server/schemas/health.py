"""The skin-health panel's answer (``server/health.py``)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

from smi_console.server.schemas.live import Stream

Verdict = Literal["ok", "warn", "bad"]
# one cell: [verdict, reason] (a bounded list, see schemas/live.py)
CellVerdict = Annotated[list[str], Field(min_length=2, max_length=2)]


class VerdictCounts(BaseModel):
    """Cells per verdict."""

    ok: int
    warn: int
    bad: int


class PatchVerdict(BaseModel):
    """One patch's health."""

    verdict: Verdict
    counts: VerdictCounts
    notes: list[str] = Field(description="what could not be judged, and why")
    rest_s: float = Field(description="seconds of the window the patch was at rest")
    cells: list[CellVerdict] = Field(
        description="per cell in the canonical order: [verdict, one-line reason]"
    )


class Patches(BaseModel):
    """Both patches."""

    left: PatchVerdict
    right: PatchVerdict


class Health(BaseModel):
    """Skin health over the last frames the live loop received."""

    verdict: Literal["ok", "warn", "bad", "unknown"] = Field(
        description="the worst verdict; unknown before there are frames to judge"
    )
    problems: list[str] = Field(description="the first problems, bad cells first")
    patches: Patches | None = Field(description="per patch; null before there are frames")
    window_s: float = Field(description="seconds of frames assessed")
    stream: Stream | None = Field(description="a network source's counters; null otherwise")
