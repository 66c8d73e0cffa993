"""Answers of the trajectory routes: records, the list, frames, edits, counts, suggestions."""

from __future__ import annotations

from pydantic import MISSING, BaseModel, Field

from smi_console.data.meta import PatchSide, Source, Support
from smi_console.server.schemas.base import sometimes


class TrajectoryRecord(BaseModel):
    """One stored trajectory's metadata (``dataset.record_json``)."""

    id: int = Field(description="trajectory id (SQLite rowid)")
    label: str = Field(description="class slug")
    side: PatchSide
    support: Support
    operator: str
    source: Source
    tags: list[str]
    seed: int | None = Field(description="generator seed; null when not generated")
    onset_step: int | None = Field(description="step the target motion starts, if known")
    action_step: int | None = Field(description="step its distinguishing action begins")
    prior_label: str | None = Field(description="the motion in progress at the start")
    created: float = Field(description="seconds since the epoch")
    deleted: bool = Field(description="soft-deleted (undoable)")
    steps: int = Field(description="number of frames")
    key: str = Field(description="content key: the first 16 hex digits of the signals' SHA-256")
    new: bool | None | MISSING = sometimes(
        "the list only: not known to the active model (it neither trained nor validated on "
        "it); null when the active model has no record of what it knew"
    )


class TrajectoryList(BaseModel):
    """The trajectories matching a filter, newest first."""

    total: int = Field(description="how many match (the items stop at the limit)")
    items: list[TrajectoryRecord]


class TrajectoryFrames(BaseModel):
    """One trajectory with its frames, for playback."""

    record: TrajectoryRecord
    steps: int = Field(description="rows of the frames (T)")
    width: int = Field(description="columns of the frames (301)")
    frames: str = Field(description="base64 of (steps, width) uint8, row-major (value x 255)")


class Deleted(BaseModel):
    """A trajectory was soft-deleted (undo restores it)."""

    deleted: int = Field(description="its id")


class Undone(BaseModel):
    """What the last undo reverted."""

    op: str = Field(description='store operations undone, "+"-joined (e.g. "relabel+tag")')
    id: int = Field(description="the trajectory they touched")


class ClassCounts(BaseModel):
    """Trajectories per class (deleted ones excluded), in class order."""

    classes: list[str] = Field(description="the 17 class slugs")
    counts: list[int] = Field(description="one count per class")


class Suggestion(BaseModel):
    """A class worth recording next, and why."""

    class_: str = Field(alias="class", description="class slug")
    score: float = Field(description="need: 1 - validation ACC, plus 0.5 when scarce")
    why: str = Field(description="the reasons, in words")


class Suggestions(BaseModel):
    """Up to five classes ranked by need."""

    items: list[Suggestion]
