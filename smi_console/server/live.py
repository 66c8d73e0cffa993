"""What the console needs from a live loop: commands in, immutable snapshots out.

The control package owns the real loop (physics, classifier, mapping, IK, safety). The
console talks to any object with this shape through :class:`LiveLoop`, so the server does
not depend on how the loop is built; :mod:`smi_console.server.adapter` wraps the control
loop, :class:`smi_console.server.idle.IdleLoop` stands in when no simulation is available.
A tick has one shape from the loop to the browser: the loop's own
:class:`~smi_console.control.snapshot.Snapshot`, which :mod:`.encode` turns into JSON.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from smi_console.control import commands
from smi_console.control.snapshot import Snapshot
from smi_console.sim.task_scenes import TaskName

InjectSides = Literal["left", "right", "both"]


# The console sends the live loop's own intents (one vocabulary, defined by the control
# package); any loop that accepts them (the control loop, the idle stand-in) fits.
Inject = commands.Inject
StopInject = commands.StopInject
Poke = commands.Poke
EStop = commands.EStop
Release = commands.Release
Teleop = commands.Teleop
BaseLock = commands.BaseLock
ResetScene = commands.ResetScene
SwapModel = commands.SwapModel


# The console's own intents for demonstration tasks: the adapter around the loop handles
# them (it rebuilds the scene, and runs the demo driver after each tick), not the loop.
@dataclass(frozen=True)
class LoadTask:
    """Rebuild the live scene with ``task``'s objects ("none": the plain scene)."""

    task: TaskName


@dataclass(frozen=True)
class RunDemo:
    """Let the simulated operator perform the loaded task (``resume``: carry on after a
    take-over instead of starting again from the home pose)."""

    seed: int = 0
    resume: bool = False


@dataclass(frozen=True)
class StopDemo:
    """Stop the simulated operator (the scene stays as it is)."""


TaskIntent = LoadTask | RunDemo | StopDemo
Command = commands.Intent | TaskIntent


class LiveLoop(Protocol):
    """The live loop as the console uses it."""

    def start(self) -> None:
        """Start ticking (in its own thread)."""

    def stop(self) -> None:
        """Stop ticking and join the thread."""

    def submit(self, command: Command) -> None:
        """Queue a command; never blocks on the tick."""

    @property
    def simulation(self) -> bool:
        """Whether there is physics behind it (``False``: the idle stand-in)."""

    @property
    def error(self) -> str | None:
        """The last unexpected error of a tick, ``None`` if none."""

    def snapshot(self) -> Snapshot:
        """The latest published snapshot."""

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` skin frames, ``(k, 2, 301)`` with ``k <= n``, oldest first."""

    def history_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The same frames and ``(k, 2)`` which patch delivered in each."""
