"""Metadata of one stored trajectory (the signals live beside it in the store)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

from smi_console.classes import CLASS_SLUGS
from smi_console.errors import UnknownNameError

Source = Literal["sim", "recorded", "imported"]
SOURCES: tuple[Source, ...] = ("sim", "recorded", "imported")
Support = Literal["elastomer", "pla"]
SUPPORTS: tuple[Support, ...] = ("elastomer", "pla")
PatchSide = Literal["left", "right"]
PATCH_SIDES: tuple[PatchSide, ...] = ("left", "right")


@dataclass(frozen=True)
class TrajectoryMeta:
    """Everything the store keeps about a trajectory besides its ``(T, 301)`` signals.

    Attributes:
        label: class slug of the target motion (one label per trajectory).
        side: the patch it was measured on (stored in the mirrored cell order).
        support: ``elastomer`` (soft) or ``pla`` (rigid) patch support.
        operator: operator profile name (``"human"`` or free text for recorded data).
        source: ``sim`` (generated), ``recorded`` (from the console), ``imported``.
        seed: generator seed that reproduces it, ``None`` if not generated.
        onset_step: step at which the target motion starts (trick 2), if known.
        action_step: step at which the target's distinguishing action begins (the
            torque's moment, the grab's pull, the push ramp, the first stroke, the drag;
            the onset for no-touch), if known. Steps from here on are the ones a perfect
            classifier can get right: the data's accuracy ceiling is their share.
        prior_label: the motion in progress at the start of the trajectory, if known.
        tags: free-form tags.
        params: JSON-serialisable generator parameters (force level, placement, ...).
        created: creation time, seconds since the epoch.
    """

    label: str
    side: PatchSide
    support: Support = "elastomer"
    operator: str = "default"
    source: Source = "sim"
    seed: int | None = None
    onset_step: int | None = None
    action_step: int | None = None
    prior_label: str | None = None
    tags: tuple[str, ...] = ()
    params: dict[str, Any] = field(default_factory=dict)
    created: float = field(default_factory=time.time)

    def __post_init__(self) -> None:
        if self.label not in CLASS_SLUGS:
            raise UnknownNameError("contact-motion class", self.label, CLASS_SLUGS)
        if self.prior_label is not None and self.prior_label not in CLASS_SLUGS:
            raise UnknownNameError("contact-motion class", self.prior_label, CLASS_SLUGS)
        if self.side not in PATCH_SIDES:
            raise UnknownNameError("patch side", self.side, PATCH_SIDES)
        if self.support not in SUPPORTS:
            raise UnknownNameError("support", self.support, SUPPORTS)
        if self.source not in SOURCES:
            raise UnknownNameError("source", self.source, SOURCES)
        object.__setattr__(self, "tags", tuple(self.tags))
