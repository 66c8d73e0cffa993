"""Optimizer state and training progress on disk (safetensors + JSON), for resuming."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from smi_console.classifier.checkpoint import (
    STATE_JSON,
    STATE_WEIGHTS,
    read_tensors,
    save_tensors,
    write_json,
)
from smi_console.errors import ModelError


def save_train_state(
    path: Path, optimizer: torch.optim.Optimizer, progress: dict[str, Any]
) -> None:
    """Write the optimizer's tensors and scalars plus ``progress`` (epoch, history, ...)."""
    sd = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    scalars: dict[str, dict[str, Any]] = {}
    for idx, st in sd["state"].items():
        for key, val in st.items():
            if isinstance(val, torch.Tensor):
                tensors[f"{idx}.{key}"] = val
            else:
                scalars.setdefault(str(idx), {})[key] = val
    groups = [{k: v for k, v in g.items()} for g in sd["param_groups"]]
    save_tensors(path / STATE_WEIGHTS, tensors)
    write_json(
        path / STATE_JSON,
        {"optimizer": {"scalars": scalars, "param_groups": groups}, "progress": progress},
    )


def load_train_state(path: Path, optimizer: torch.optim.Optimizer) -> dict[str, Any]:
    """Restore the optimizer from :func:`save_train_state`; returns the saved progress."""
    p = path / STATE_JSON
    if not p.is_file():
        raise ModelError(f"cannot resume: {p} is missing (train without --resume first)")
    try:
        doc = json.loads(p.read_text())
        scalars = doc["optimizer"]["scalars"]
        groups = doc["optimizer"]["param_groups"]
        progress = doc["progress"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ModelError(f"{p}: corrupt training state ({exc!r})") from None
    tensors = read_tensors(path / STATE_WEIGHTS)
    state: dict[int, dict[str, Any]] = {}
    for name, val in tensors.items():
        idx, key = name.split(".", 1)
        state.setdefault(int(idx), {})[key] = val
    for idx, vals in scalars.items():
        state.setdefault(int(idx), {}).update(vals)
    for g in groups:
        if isinstance(g.get("betas"), list):
            g["betas"] = tuple(g["betas"])
    try:
        optimizer.load_state_dict({"state": state, "param_groups": groups})
    except (ValueError, KeyError) as exc:
        raise ModelError(f"{p}: optimizer state does not fit the model ({exc})") from None
    return progress
