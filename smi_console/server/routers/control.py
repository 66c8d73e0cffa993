"""Injection, poke, e-stop, teleop, the base lock and reset: each handler only queues a
command."""

from __future__ import annotations

from fastapi import APIRouter, Depends
from pydantic import Field

from smi_console.data.meta import PatchSide
from smi_console.server import live
from smi_console.server.routers.body import Body
from smi_console.server.routers.deps import check_class, check_operator, get_state
from smi_console.server.routers.errors import ERROR_RESPONSES
from smi_console.server.schemas.control import (
    BaseLockQueued,
    InjectQueued,
    PokeQueued,
    Queued,
    TeleopQueued,
)
from smi_console.server.state import ConsoleState
from smi_console.skin.frame import N_CELLS

router = APIRouter(prefix="/api", tags=["control"], responses=ERROR_RESPONSES)


class InjectRequest(Body):
    """A motion for the simulated operator hand."""

    patch: live.InjectSides = "right"
    motion: str = Field(description="class slug, one of /api/meta classes")
    force: float = Field(1.0, ge=0.1, le=3.0, description="force level (1 = nominal)")
    duration_s: float = Field(3.75, ge=0.2, le=30.0)
    operator: str = "default"
    hold: bool = False


class PokeRequest(Body):
    """A short press on one cell."""

    patch: PatchSide
    cell: int = Field(ge=0, le=N_CELLS - 1)


class TeleopRequest(Body):
    """Teleoperation on or off."""

    enabled: bool


class BaseLockRequest(Body):
    """The mobile base locked (wheel commands not applied) or free."""

    locked: bool


def _sides(patch: live.InjectSides) -> tuple[PatchSide, ...]:
    return ("left", "right") if patch == "both" else (patch,)


@router.post("/inject", summary="Play a motion on one or both patches")
def inject(req: InjectRequest, state: ConsoleState = Depends(get_state)) -> InjectQueued:
    """Queue an injection; the motion becomes the default label of the next recording."""
    check_class(req.motion)
    check_operator(req.operator, state.operator)
    state.check_can_inject()
    cmd = live.Inject(
        sides=_sides(req.patch),
        motion=req.motion,
        force=req.force,
        duration_s=req.duration_s,
        operator=req.operator,
        hold=req.hold,
    )
    with state.lock:
        state.last_inject = cmd
        state.loop.submit(cmd)
    return InjectQueued(queued="inject", motion=req.motion, sides=list(cmd.sides))


@router.post("/inject/stop", summary="Release the hand (ends a held motion)")
def inject_stop(state: ConsoleState = Depends(get_state)) -> Queued:
    state.loop.submit(live.StopInject())
    return Queued(queued="stop")


@router.post("/poke", summary="Press one cell briefly")
def poke(req: PokeRequest, state: ConsoleState = Depends(get_state)) -> PokeQueued:
    state.check_can_inject()
    state.loop.submit(live.Poke(side=req.patch, cell=req.cell))
    return PokeQueued(queued="poke", patch=req.patch, cell=req.cell)


@router.post("/estop", summary="Latch the emergency stop")
def estop(state: ConsoleState = Depends(get_state)) -> Queued:
    state.loop.submit(live.EStop())
    return Queued(queued="estop")


@router.post("/estop/release", summary="Release the emergency stop")
def release(state: ConsoleState = Depends(get_state)) -> Queued:
    state.loop.submit(live.Release())
    return Queued(queued="release")


@router.post("/teleop", summary="Enable or disable teleoperation")
def teleop(req: TeleopRequest, state: ConsoleState = Depends(get_state)) -> TeleopQueued:
    state.loop.submit(live.Teleop(enabled=req.enabled))
    return TeleopQueued(queued="teleop", enabled=req.enabled)


@router.post("/base-lock", summary="Lock or free the mobile base (the arms still follow)")
def base_lock(req: BaseLockRequest, state: ConsoleState = Depends(get_state)) -> BaseLockQueued:
    state.loop.submit(live.BaseLock(locked=req.locked))
    return BaseLockQueued(queued="base-lock", locked=req.locked)


@router.post("/reset", summary="Reset the scene to the home pose")
def reset(state: ConsoleState = Depends(get_state)) -> Queued:
    state.loop.submit(live.ResetScene())
    return Queued(queued="reset")
