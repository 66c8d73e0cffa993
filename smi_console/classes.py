"""The 17 contact-motion classes of the paper's Table I, with stable slugs.

Slugs are used everywhere (CLI, API, files). The index order here is the classifier's
output order and never changes; add new classes only at the end.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from smi_console.errors import UnknownNameError

CLASS_SLUGS: tuple[str, ...] = (
    "torque-left",
    "torque-right",
    "torque-forward",
    "torque-backward",
    "torque-clock",
    "torque-anticlock",
    "grab-left",
    "grab-right",
    "grab-forward",
    "grab-backward",
    "grab-clock",
    "grab-anticlock",
    "touch-outside",
    "touch-inside",
    "push",
    "pull",
    "no-touch",
)
N_CLASSES = len(CLASS_SLUGS)
NO_TOUCH = "no-touch"
TORQUE_CLASSES: tuple[str, ...] = CLASS_SLUGS[:6]
GRAB_CLASSES: tuple[str, ...] = CLASS_SLUGS[6:12]


def class_index(slug: str, classes: Sequence[str] = CLASS_SLUGS) -> int:
    """Index of ``slug`` in ``classes``; raises :class:`UnknownNameError` listing the valid ones."""
    try:
        return list(classes).index(slug)
    except ValueError:
        raise UnknownNameError("contact-motion class", slug, classes) from None


def parse_classes(spec: str | Iterable[str] | None) -> tuple[str, ...]:
    """Parse ``"torque-left,push"`` (or a list) into validated slugs; ``None`` means all 17."""
    if spec is None:
        return CLASS_SLUGS
    items = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else list(spec)
    items = [s for s in items if s]
    for s in items:
        class_index(s)
    if len(set(items)) != len(items):
        raise UnknownNameError("duplicate class list", ",".join(items), CLASS_SLUGS)
    return tuple(items)


def display_name(slug: str) -> str:
    """``torque-anticlock`` → ``Torque anticlock``."""
    class_index(slug)
    return slug.replace("-", " ").capitalize()
