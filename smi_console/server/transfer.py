"""Export and import of the dataset as one portable ``.npz`` file (the store's own format)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from smi_console.data.portable import export_dataset, import_dataset


def export_to(store: Any, out: Path) -> int:
    """Write the whole store (deleted ones flagged) to ``out``; returns the trajectory count."""
    return int(export_dataset(store, out).n_trajectories)


def import_from(store: Any, file: Path) -> list[int]:
    """Add every trajectory of an exported file (marked ``imported``); returns the new ids."""
    return [int(i) for i in import_dataset(file, store, mark_imported=True)]
