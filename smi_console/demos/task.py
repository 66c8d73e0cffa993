"""A task: its scene, its steps, and its success test (one file per task in tasks/)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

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
    """

    name: str
    goal: Callable[[TaskView], Goal]
    done: Callable[[TaskView], bool] | None = None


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
