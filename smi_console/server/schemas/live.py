"""One loop tick as JSON (``encode.snapshot_json``), without the frames."""

from __future__ import annotations

from typing import Annotated, Literal, TypeVar

from pydantic import MISSING, BaseModel, Field

from smi_console.server.schemas.base import sometimes
from smi_console.sources.base import SourceKind

T = TypeVar("T")
# Fixed lengths as bounded lists, not tuples: a tuple's schema (prefixItems) is valid
# OpenAPI 3.1, but the schema fuzzer's response check refuses it.
PerPatch = Annotated[list[T], Field(min_length=2, max_length=2)]  # left, right
Position = Annotated[list[float], Field(min_length=3, max_length=3)]  # x, y, z


class Safety(BaseModel):
    """The safety state of the tick (the same keys from every live loop), and an error
    line when a command or a tick fails."""

    estop: bool = Field(description="the e-stop is latched (release it to move again)")
    watchdog: Literal["ok", "overdue"] = Field(description="overdue: no good skin frame lately")
    malformed: bool = Field(description="a malformed-frame fault is active")
    side_stopped: PerPatch[bool] = Field(
        description="per patch (left, right): commands stopped (No touch, low force, silent)"
    )
    side_stale: PerPatch[bool] = Field(
        description="per patch: stopped because that patch sent no frame within the watchdog's timeout"
    )
    teleop: bool = Field(description="teleoperation is enabled")
    base_locked: bool = Field(
        description="the mobile base is locked: wheel commands are computed but not applied"
    )
    ik: str = Field(description='"ok", or why the last IK step was not applied')
    simulation: bool = Field(description="false: no physics (the idle stand-in loop)")
    last_event: str | None = Field(description="the latest safety event, in words")
    last_error: str | MISSING = sometimes("the last command the loop could not carry out")
    loop_error: str | MISSING = sometimes("why the last tick failed (the e-stop was latched)")


class Stream(BaseModel):
    """A network source's counters since it started (sequence numbers per patch)."""

    received: int = Field(description="well-formed datagrams received")
    lost: int = Field(description="frames never received (gaps skipped at playout)")
    duplicated: int = Field(description="datagrams whose sequence number had already come")
    reordered: int = Field(description="datagrams that came after a newer one, still played")
    late: int = Field(description="datagrams that came after their turn (dropped)")
    dropped: int = Field(description="frames dropped to keep the playout buffer short")
    malformed: int = Field(description="datagrams refused (see last_malformed)")
    restarts: int = Field(description="times a patch's sequence restarted")
    rate_hz: PerPatch[float] = Field(description="per patch: frames received in the last second")
    latency_ms: float | None = Field(description="median sensor timestamp → playout (ms)")
    latency_p95_ms: float | None = Field(description="its 95th percentile (ms)")
    last_malformed: str = Field(description="why the last refused datagram was refused")
    silent_s: float | None = Field(description="seconds since the last good datagram")


class Source(BaseModel):
    """Where the loop's skin frames come from."""

    kind: SourceKind = Field(description="which source")
    name: str = Field(description="where its frames come from, in words")
    can_inject: bool = Field(description="whether the simulated hand can perform motions")
    note: str = Field(description="why it cannot (shown beside the injection controls)")
    position: PerPatch[int] | None = Field(description="a recording's [frame, of]")
    looping: bool = Field(description="a recording starts again at its end")
    ended: bool = Field(description="a recording reached its end and is silent")
    stream: Stream | MISSING = sometimes("a network source's counters")


class Touch(BaseModel):
    """What the simulated hand does on one patch."""

    motion: str = Field(description="class slug of the motion (poke: a cell pressed)")
    since: float = Field(description="loop time it started (s)")
    until: float | None = Field(description="loop time the hand is released; null while held")
    poke: int | MISSING = sometimes("the poked cell")


class Task(BaseModel):
    """Where the demonstration task of a task scene stands (``control.snapshot.TaskStatus``)."""

    task: Literal["coffee", "box", "cart"] = Field(description="the task's name")
    title: str = Field(description="what the task is")
    state: Literal["loaded", "starting", "running", "taken-over", "success", "failed"] = Field(
        description="loaded: no demo running; starting: reset, objects placed, settling; "
        "running: the simulated operator works; taken-over: a person injected, the operator "
        "waits; success; failed"
    )
    step: str = Field(description="the current step")
    step_index: int = Field(ge=0, description="its index (0-based; = steps once all are done)")
    steps: int = Field(ge=1, description="how many steps the task has")
    elapsed_s: float = Field(ge=0, description="simulated time since the demo started (s)")
    motions: int = Field(ge=0, description="contact motions the operator performed")
    misread: int = Field(ge=0, description="of those, the ones the robot obeyed as another class")
    redos: int = Field(
        ge=0,
        description="times the operator went back to take hold again (a step's precondition, "
        "such as both grippers on the cart's grips, failed for 1 s)",
    )
    seed: int = Field(description="the object placement's seed")
    message: str = Field(description="why it failed, or what to do next")


class LiveView(BaseModel):
    """One tick of the live loop: classifier output, commands, forces, safety, timing."""

    seq: int = Field(description="tick number (restarts when the scene is reset)")
    t: float = Field(description="simulated time (s)")
    probs: PerPatch[list[float]] | None = Field(
        description="per patch (left, right): the 17 class probabilities; null without a classifier"
    )
    pred: PerPatch[str | None] = Field(
        description="per patch: the most probable class slug; null without a classifier"
    )
    commands: PerPatch[list[float]] = Field(
        description="per patch: the 8 mapped commands (see /api/meta commands)"
    )
    ft: PerPatch[Position] = Field(description="per patch: pseudo-force F_t (N)")
    safety: Safety
    latency_ms: dict[str, float] = Field(description="per stage: the last tick's time (ms)")
    rtf: float = Field(description="real-time factor over the last second")
    injecting: dict[Literal["left", "right"], Touch] | None = Field(
        description="per patch, what the simulated hand does; null when idle"
    )
    source: Source | None = Field(description="where the skin frames come from")
    frame_valid: PerPatch[bool] = Field(description="per patch: it delivered a frame this tick")
    model: str | None = Field(description="the active classifier; null when off")
    targets: dict[str, Position] = Field(
        description="commanded end-effector target positions (m, world)"
    )
    task: Task | None = Field(
        description="the demonstration task of a task scene; null in the plain scene"
    )
