"""A task: its scene, its steps, and its success test (one file per task in tasks/)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from smi_console.errors import ConfigError
from smi_console.sim.task_scenes import TaskName

from .goals import Goal
from .view import TaskView


@dataclass(frozen=True)
class Step:
    """One step of a task.

    Attributes:
        name: what the step does ("grasp the cup").
        goal: the goal, computed from the view when the step begins.
        done: the step's end where the goal is only the means (the button is pressed);
            without it the step ends when the goal is reached.
        holds: what the step needs to stay true while it runs (both grippers on the
            cart's grips during the push). The operator watches it: when it fails, the
            operator lets go of the patch and goes back to the step ``redo_from`` (a
            person who sees a grip slip takes hold again).
        redo_from: the name of the step to go back to when ``holds`` fails.
    """

    name: str
    goal: Callable[[TaskView], Goal]
    done: Callable[[TaskView], bool] | None = None
    holds: Callable[[TaskView], bool] | None = None
    redo_from: str | None = None

    def __post_init__(self) -> None:
        if (self.holds is None) != (self.redo_from is None):
            raise ConfigError(f"step {self.name!r}: give holds and redo_from together")

    def lost(self, view: TaskView) -> bool:
        """Whether what the step needs no longer holds."""
        return self.holds is not None and not self.holds(view)


class Task(Protocol):
    """What a task file defines."""

    name: str  # the CLI's name: "coffee"
    title: str  # the episode's task string: "make coffee"
    scene: TaskName  # the scene it runs in
    time_limit_s: float  # simulated time before the run counts as failed
    bodies: tuple[str, ...]  # bodies the operator watches
    sites: tuple[str, ...]  # sites it watches
    joints: tuple[str, ...]  # joints it reads

    def steps(self) -> tuple[Step, ...]:
        """The steps, in order."""

    def success(self, view: TaskView) -> bool:
        """Whether the task is complete."""

    def failure(self, view: TaskView) -> str | None:
        """Why the task can no longer succeed (an object fell), or ``None``."""


def above(p: np.ndarray, dz: float) -> np.ndarray:
    """``p`` raised by ``dz`` (m)."""
    return np.asarray(p, np.float64) + np.array([0.0, 0.0, dz])
