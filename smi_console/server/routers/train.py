"""Retrain: start, status, cancel (one job at a time, in its own process)."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Depends
from pydantic import Field

from smi_console.server.routers.body import Body
from smi_console.server.routers.deps import get_state, need
from smi_console.server.routers.errors import ERROR_RESPONSES
from smi_console.server.schemas.train import JobStatus
from smi_console.server.state import ConsoleState

# A quick update (docs/results/iterative-loop.md, chosen by measurement there): each
# epoch replays a fresh draw of 250 known trajectories beside the new ones (a fixed draw
# of 400 learnt and kept no better in 2 seeds and took 1.4-1.5x as long), 10 epochs at a
# learning rate of 2e-4, validated once, after the last epoch (the comparison reads only
# the final model; a validation pass after every epoch cost 18 of a quick update's 144 s).
QUICK_REPLAY = 250
QUICK_REPLAY_EACH_EPOCH = True
QUICK_EPOCHS = 10
QUICK_LR = 2e-4
FULL_EPOCHS = 20  # a retrain that is not a quick update (a fresh model, a full fine-tune)

router = APIRouter(prefix="/api", tags=["train"], responses=ERROR_RESPONSES)


class TrainRequest(Body):
    """Options of a retrain (small defaults keep it quick on a laptop)."""

    epochs: int | None = Field(
        None,
        ge=1,
        le=1000,
        description=f"passes over the training trajectories (default: {QUICK_EPOCHS} for a quick "
        f"update, {FULL_EPOCHS} otherwise)",
    )
    fine_tune: bool = Field(True, description="start from the active model's weights")
    seed: int = Field(0, ge=0)
    val_fraction: float = Field(0.2, gt=0.0, lt=0.9)
    preset: Literal["paper", "quick"] = Field(
        "paper",
        description="paper: 681k parameters, AdaTerm; quick: a small model (32 units) with "
        "Adam at lr 1e-2, for a few recorded trajectories (ignored when fine-tuning)",
    )
    hidden: int | None = Field(None, ge=4, le=1024, description="LSTM size when not fine-tuning")
    lr: float | None = Field(
        None,
        gt=0.0,
        le=1.0,
        description=f"learning rate (default: {QUICK_LR} for a quick update, else the preset's)",
    )
    replay: int | None = Field(
        QUICK_REPLAY,
        ge=0,
        le=100_000,
        description="when fine-tuning, a quick update: train on the trajectories new since the "
        "active model plus this many it knew (replayed against forgetting); null: on every "
        "trajectory (a full fine-tune)",
    )
    replay_each_epoch: bool = Field(
        QUICK_REPLAY_EACH_EPOCH,
        description="a quick update draws its replay afresh each epoch from every known "
        "trajectory (false: one draw for the whole update)",
    )


@router.post("/train", summary="Start a retrain on the current dataset (409 if one runs)")
def start(req: TrainRequest, state: ConsoleState = Depends(get_state)) -> JobStatus:
    need(state.jobs, "training")
    need(state.dataset, "the trajectory store")
    with state.lock:
        opts = req.model_dump()
        act = state.registry.active() if state.registry is not None else None
        opts["base_model"] = act.path if (act is not None and req.fine_tune) else None
        if opts["base_model"] is None:
            opts["replay"] = None  # a fresh model learns from every trajectory
        quick = opts["base_model"] is not None and opts["replay"] is not None
        if opts["epochs"] is None:
            opts["epochs"] = QUICK_EPOCHS if quick else FULL_EPOCHS
        if quick and opts["lr"] is None:
            opts["lr"] = QUICK_LR
        if quick:  # validated once, after the last epoch (QUICK_EPOCHS' note)
            opts["validate_every"] = opts["epochs"]
        if req.preset == "quick" and opts["base_model"] is None:
            opts.update(hidden=req.hidden or 32, optimizer="adam", batch_size=8)
            opts["lr"] = req.lr or 1e-2
        job = state.jobs.start(state.dataset.directory, opts, data_hash=state.dataset.data_hash())
    return JobStatus.model_validate(job)


@router.get("/train", summary="Status of the last retrain (progress, curves, result)")
def status(state: ConsoleState = Depends(get_state)) -> JobStatus:
    need(state.jobs, "training")
    return JobStatus.model_validate(state.jobs.status())


@router.post("/train/cancel", summary="Cancel the running retrain")
def cancel(state: ConsoleState = Depends(get_state)) -> JobStatus:
    need(state.jobs, "training")
    return JobStatus.model_validate(state.jobs.cancel())
