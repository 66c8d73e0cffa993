"""The demonstration tasks: pick one (its scene is loaded), run the simulated operator on
it, take over with injections (the control routes), stop it."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Depends
from pydantic import Field

from smi_console.errors import StateConflictError
from smi_console.server import live
from smi_console.server.routers.body import Body
from smi_console.server.routers.deps import get_state
from smi_console.server.routers.errors import ERROR_RESPONSES
from smi_console.server.schemas.tasks import (
    DemoQueued,
    TaskChoice,
    TaskInfo,
    TaskList,
    TaskQueued,
)
from smi_console.server.state import ConsoleState

router = APIRouter(prefix="/api", tags=["tasks"], responses=ERROR_RESPONSES)


class TaskRequest(Body):
    """Which task's scene the live loop should hold ("none": the plain scene)."""

    task: TaskChoice


class DemoRequest(Body):
    """What the simulated operator should do."""

    action: Literal["run", "resume", "stop"] = Field(
        description="run: start from the home pose; resume: carry on after a take-over; "
        "stop: stop the operator"
    )
    seed: int = Field(0, ge=0, le=2**31 - 1, description="the object placement's seed")


def _why_not(state: ConsoleState) -> str:
    """Why this console cannot load a task scene ("" when it can)."""
    loop = state.loop
    if not loop.simulation:
        return "the simulation is off (--no-sim): there is no scene to load objects into"
    src = loop.snapshot().source
    if src is not None and src.kind != "sim":
        return f"the frame source is {src.name}: task scenes need the simulated skin"
    return ""


def _loaded(state: ConsoleState) -> TaskChoice:
    task = state.loop.snapshot().task
    return "none" if task is None else task.task  # type: ignore[return-value]


@router.get("/tasks", summary="The demonstration tasks and the one loaded")
def tasks(state: ConsoleState = Depends(get_state)) -> TaskList:
    from smi_console.demos.tasks import TASK_NAMES, get_task

    infos = []
    for name in TASK_NAMES:
        t = get_task(name)
        infos.append(
            TaskInfo(
                name=name,  # type: ignore[arg-type]
                title=t.title,
                steps=[s.name for s in t.steps()],
                time_limit_s=t.time_limit_s,
            )
        )
    why = _why_not(state)
    return TaskList(tasks=infos, loaded=_loaded(state), can_load=not why, note=why)


@router.put("/task", summary="Load a task's scene (or the plain one)")
def load_task(req: TaskRequest, state: ConsoleState = Depends(get_state)) -> TaskQueued:
    """The live loop rebuilds its scene with the task's objects: the robot goes home,
    teleoperation goes off, the classifier stays."""
    why = _why_not(state)
    if why:
        raise StateConflictError(f"cannot load a task: {why}")
    if state.recording is not None and not state.recording.get("finished"):
        raise StateConflictError("a recording is running: stop it before changing scenes")
    state.loop.submit(live.LoadTask(task=req.task))
    return TaskQueued(queued="task", task=req.task)


@router.post("/demo", summary="Run, resume or stop the simulated operator on the task")
def demo(req: DemoRequest, state: ConsoleState = Depends(get_state)) -> DemoQueued:
    """The operator performs the task through the skin; an injection takes over."""
    snap = state.loop.snapshot()
    if snap.task is None:
        raise StateConflictError("no task is loaded: pick one with PUT /api/task first")
    if req.action == "run" and snap.model is None:
        raise StateConflictError(
            "no classifier is active: activate a model on the Train tab before a demo"
        )
    if req.action == "resume" and snap.task.state != "taken-over":
        raise StateConflictError(
            f"nothing to resume: the demo is {snap.task.state} (resume follows a take-over)"
        )
    cmd = (
        live.StopDemo() if req.action == "stop" else live.RunDemo(req.seed, req.action == "resume")
    )
    state.loop.submit(cmd)
    return DemoQueued(queued="demo", action=req.action, seed=req.seed)
