"""Scales at which the experiments run: the paper's, this machine's, and CI's."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from smi_console.errors import UnknownNameError

PresetName = Literal["paper", "local", "quick"]


@dataclass(frozen=True)
class Preset:
    """One scale of the experiment protocol.

    Attributes:
        seeds: training seeds per condition (the paper: 9).
        epochs: epochs per run for the 17-class experiments (the paper: 200).
        support_epochs: epochs per run for the support experiment (the paper: 150).
        per_class: trajectories per class of the 17-class dataset (None: the paper's
            1038 in all, 61 or 62 a class).
        support_per_class: trajectories per Torque class and support (the paper: 25).
        model: layer sizes passed to ``ModelConfig`` (``{}`` = the paper's 681,523).
        batch_size: trajectories per batch (the paper: 128).
    """

    seeds: int
    epochs: int
    support_epochs: int
    per_class: int | None
    support_per_class: int
    model: dict[str, Any]
    batch_size: int = 128


PRESETS: dict[str, Preset] = {
    "paper": Preset(
        seeds=9, epochs=200, support_epochs=150, per_class=None, support_per_class=25, model={}
    ),
    # What a 2-core machine finishes in about an hour per experiment.
    "local": Preset(
        seeds=3, epochs=30, support_epochs=60, per_class=None, support_per_class=25, model={}
    ),
    # Plumbing only (CI): tiny data and a tiny model, seconds per job.
    "quick": Preset(
        seeds=2,
        epochs=2,
        support_epochs=2,
        per_class=3,
        support_per_class=3,
        model={"encoder": (16,), "hidden": 16, "classifier": (16,), "predictor": (16,)},
        batch_size=16,
    ),
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; raises listing the valid ones."""
    if name not in PRESETS:
        raise UnknownNameError("preset", name, PRESETS)
    return PRESETS[name]
