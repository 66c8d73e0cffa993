"""The trajectory list: filter, get (for playback), relabel, tag, delete, undo, counts."""

from __future__ import annotations

import base64
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Depends, Path, Query
from pydantic import Field

from smi_console.classes import CLASS_SLUGS
from smi_console.data.trained import read_trained
from smi_console.errors import ModelError
from smi_console.server.routers.body import Body
from smi_console.server.routers.deps import check_class, get_state, need
from smi_console.server.routers.errors import ERROR_RESPONSES
from smi_console.server.schemas.trajectories import (
    ClassCounts,
    Deleted,
    Suggestions,
    TrajectoryFrames,
    TrajectoryList,
    TrajectoryRecord,
    Undone,
)
from smi_console.server.state import ConsoleState
from smi_console.server.suggest import suggestions

router = APIRouter(prefix="/api", tags=["trajectories"], responses=ERROR_RESPONSES)

TrajectoryId = Annotated[int, Path(ge=1, le=2**63 - 1, description="trajectory id (SQLite rowid)")]


class PatchRequest(Body):
    """Changes to one trajectory."""

    label: str | None = Field(None, description="new class slug")
    add_tags: list[str] = Field(default_factory=list, max_length=32)
    remove_tags: list[str] = Field(default_factory=list, max_length=32)


@router.get("/trajectories", summary="List trajectories, optionally filtered")
def list_trajectories(
    *,
    label: str | None = None,
    side: Literal["left", "right"] | None = None,
    operator: str | None = None,
    source: Literal["sim", "recorded", "imported"] | None = None,
    tag: str | None = None,
    include_deleted: bool = False,
    limit: int = Query(500, ge=1, le=100_000),
    state: ConsoleState = Depends(get_state),
) -> TrajectoryList:
    need(state.dataset, "the trajectory store")
    if label:
        check_class(label)
    rows = state.dataset.list(
        label=label, side=side, operator=operator, source=source, tag=tag,
        include_deleted=include_deleted,
    )  # fmt: skip
    rows.sort(key=lambda r: r["id"], reverse=True)
    total, rows = len(rows), rows[:limit]
    known = _known(state)
    for r in rows:
        r["new"] = None if known is None else r["key"] not in known
    return TrajectoryList.model_validate({"total": total, "items": rows})


def _known(state: ConsoleState) -> frozenset[str] | None:
    """What the active model knew (its ``trained.json``), or ``None``."""
    act = state.registry.active() if state.registry is not None else None
    if act is None:
        return None
    try:
        return read_trained(act.path)
    except ModelError:
        return None


@router.get("/trajectories/{trajectory_id}", summary="One trajectory with its frames")
def get_trajectory(
    trajectory_id: TrajectoryId, state: ConsoleState = Depends(get_state)
) -> TrajectoryFrames:
    """The record plus ``frames``: base64 of ``(T, 301)`` uint8 (value × 255)."""
    need(state.dataset, "the trajectory store")
    signals, rec = state.dataset.get(trajectory_id)
    q = np.clip(signals * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return TrajectoryFrames(
        record=TrajectoryRecord.model_validate(rec),
        steps=int(q.shape[0]),
        width=int(q.shape[1]),
        frames=base64.b64encode(q.tobytes()).decode("ascii"),
    )


@router.patch("/trajectories/{trajectory_id}", summary="Relabel and/or tag a trajectory")
def patch_trajectory(
    trajectory_id: TrajectoryId, req: PatchRequest, state: ConsoleState = Depends(get_state)
) -> TrajectoryRecord:
    need(state.dataset, "the trajectory store")
    if req.label is not None:
        check_class(req.label)
    with state.lock:
        rec = state.dataset.edit(
            trajectory_id,
            label=req.label,
            add_tags=tuple(req.add_tags),
            remove_tags=tuple(req.remove_tags),
        )
        state.revs.store += 1
    return TrajectoryRecord.model_validate(rec)


@router.delete("/trajectories/{trajectory_id}", summary="Soft-delete a trajectory (undoable)")
def delete_trajectory(
    trajectory_id: TrajectoryId, state: ConsoleState = Depends(get_state)
) -> Deleted:
    need(state.dataset, "the trajectory store")
    with state.lock:
        state.dataset.delete(trajectory_id)
        state.revs.store += 1
    return Deleted(deleted=trajectory_id)


@router.post("/trajectories/undo", summary="Undo the last edit (relabel, tag, delete)")
def undo(state: ConsoleState = Depends(get_state)) -> Undone:
    need(state.dataset, "the trajectory store")
    with state.lock:
        out = state.dataset.undo()
        state.revs.store += 1
    return Undone.model_validate(out)


@router.get("/counts", summary="Trajectories per class")
def counts(state: ConsoleState = Depends(get_state)) -> ClassCounts:
    need(state.dataset, "the trajectory store")
    c = state.dataset.counts()
    return ClassCounts(classes=list(CLASS_SLUGS), counts=[int(c.get(k, 0)) for k in CLASS_SLUGS])


@router.get("/suggestions", summary="Classes to record next")
def get_suggestions(state: ConsoleState = Depends(get_state)) -> Suggestions:
    """From the active model's validation confusion and the per-class counts."""
    metrics = None
    if state.registry is not None:
        act = state.registry.active()
        metrics = act.metrics if act is not None else None
    c = state.dataset.counts() if state.dataset is not None else {}
    return Suggestions.model_validate({"items": suggestions(metrics, c)})
