"""What the console needs from a live loop: commands in, immutable views out.

The control package owns the real loop (physics, classifier, mapping, IK, safety). The
console talks to any object with this shape through :class:`LiveLoop`, so the server does
not depend on how the loop is built; :mod:`smi_console.server.adapter` wraps the control
loop, :class:`smi_console.server.idle.IdleLoop` stands in when no simulation is available.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from smi_console.control import commands

InjectSides = Literal["left", "right", "both"]


# The console sends the live loop's own intents (one vocabulary, defined by the control
# package); any loop that accepts them (the control loop, the idle stand-in) fits.
Inject = commands.Inject
StopInject = commands.StopInject
Poke = commands.Poke
EStop = commands.EStop
Release = commands.Release
Teleop = commands.Teleop
ResetScene = commands.ResetScene
SwapModel = commands.SwapModel
Command = commands.Intent


@dataclass(frozen=True)
class View:
    """One tick of the live loop as the console shows it (read-only arrays).

    Attributes:
        seq: tick number.
        t: simulated time (s).
        frames: ``(2, 301)`` skin frame (left, right).
        probs: ``(2, 17)`` class probabilities, ``None`` without a classifier.
        commands: ``(2, 8)`` mapped commands per side.
        ft: ``(2, 3)`` pseudo-force F_t per patch (N, patch frame).
        safety: e-stop latch, watchdog and teleop state.
        latency_ms: per-stage time of the last tick.
        rtf: real-time factor over the last second.
        injecting: what the hand is doing (``None`` when idle).
        xpos: ``(nbody, 3)`` world positions of the model's bodies (``None``: not drawn).
        xquat: ``(nbody, 4)`` world orientations (wxyz) of the bodies.
        targets: name → ``(pos, wxyz)`` commanded end-effector targets.
        model: name of the active classifier (``None`` when disabled).
    """

    seq: int = 0
    t: float = 0.0
    frames: np.ndarray = field(default_factory=lambda: np.zeros((2, 301), np.float32))
    probs: np.ndarray | None = None
    commands: np.ndarray = field(default_factory=lambda: np.zeros((2, 8), np.float32))
    ft: np.ndarray = field(default_factory=lambda: np.zeros((2, 3), np.float32))
    safety: dict[str, Any] = field(default_factory=dict)
    latency_ms: dict[str, float] = field(default_factory=dict)
    rtf: float = 0.0
    injecting: dict[str, Any] | None = None
    xpos: np.ndarray | None = None
    xquat: np.ndarray | None = None
    targets: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    model: str | None = None


class LiveLoop(Protocol):
    """The live loop as the console uses it."""

    def start(self) -> None:
        """Start ticking (in its own thread)."""

    def stop(self) -> None:
        """Stop ticking and join the thread."""

    def submit(self, command: Command) -> None:
        """Queue a command; never blocks on the tick."""

    def view(self) -> View:
        """The latest published view."""

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` skin frames, ``(k, 2, 301)`` with ``k <= n``, oldest first."""
