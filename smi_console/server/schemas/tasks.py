"""Answers of the task routes: the demonstration tasks, and what was queued."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

TaskChoice = Literal["none", "coffee", "box", "cart"]


class TaskInfo(BaseModel):
    """One demonstration task."""

    name: Literal["coffee", "box", "cart"] = Field(description="its name")
    title: str = Field(description="what it is")
    steps: list[str] = Field(description="its steps, in order")
    time_limit_s: float = Field(description="simulated time before a run counts as failed")


class TaskList(BaseModel):
    """The tasks, and which one the live scene holds."""

    tasks: list[TaskInfo]
    loaded: TaskChoice = Field(description="the task whose objects the scene holds")
    can_load: bool = Field(description="whether this console can change scenes")
    note: str = Field(description="why it cannot, when it cannot")


class TaskQueued(BaseModel):
    """A scene change was queued (the live loop rebuilds its scene; the tick's ``task``
    says when it holds the new one)."""

    queued: Literal["task"]
    task: TaskChoice


class DemoQueued(BaseModel):
    """A demo request was queued for the task's driver (it acts at the next tick)."""

    queued: Literal["demo"]
    action: Literal["run", "resume", "stop"]
    seed: int
