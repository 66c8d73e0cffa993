"""Export and import of the dataset as one portable file, through the store's own format."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from smi_console.errors import StoreError

# (module, export function, import function) candidates, first found wins.
_CANDIDATES: tuple[tuple[str, str, str], ...] = (
    ("smi_console.data.portable", "export_store", "import_store"),
    ("smi_console.data.transfer", "export_store", "import_store"),
    ("smi_console.data.archive", "export_archive", "import_archive"),
)


def functions() -> tuple[Callable[..., Any], Callable[..., Any]] | None:
    """``(export(store, path), import(store, path))`` of the store package, if it has them."""
    for mod_name, exp, imp in _CANDIDATES:
        try:
            mod = importlib.import_module(mod_name)
        except ImportError:
            continue
        if hasattr(mod, exp) and hasattr(mod, imp):
            return getattr(mod, exp), getattr(mod, imp)
    return None


def require() -> tuple[Callable[..., Any], Callable[..., Any]]:
    """The export/import functions, or a clear error."""
    fns = functions()
    if fns is None:
        raise StoreError("dataset export/import is not available in this installation")
    return fns
