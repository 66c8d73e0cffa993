"""The demonstration tasks, one file each; :func:`get_task` builds one by name."""

from __future__ import annotations

from smi_console.errors import check_choice

from ..task import Task

TASK_NAMES: tuple[str, ...] = ("coffee", "box", "cart")


def get_task(name: str) -> Task:
    """A fresh task object (tasks keep state during a run)."""
    check_choice("demo task", name, TASK_NAMES)
    if name == "coffee":
        from .coffee import Coffee

        return Coffee()
    if name == "box":
        from .box import Box

        return Box()
    from .cart import Cart

    return Cart()
