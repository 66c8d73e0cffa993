"""What a frame source can be asked to do: perform a contact motion, release, poke a cell.

These are the live loop's injection intents (:mod:`smi_console.control.commands`
re-exports them with the others); they live here because the source is what acts on them.
A source that cannot touch its patches (a real skin, a recording) refuses them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Inject:
    """Let the frame source perform a contact motion (the simulated hand)."""

    sides: tuple[str, ...]  # patches touched ("left", "right")
    motion: str  # class slug
    force: float = 1.0  # force level, 1 = the operator's nominal force
    duration_s: float = 2.0  # motion length (s)
    operator: str = "default"  # operator profile ("default": the first profile)
    hold: bool = False  # repeat until a StopInject arrives


@dataclass(frozen=True)
class StopInject:
    """Release the hand (ends an injection on every side)."""


@dataclass(frozen=True)
class Poke:
    """Press one cell briefly (sources that cannot, refuse it)."""

    side: str  # patch
    cell: int  # cell index in the canonical order, 0..42


SourceIntent = Inject | StopInject | Poke
