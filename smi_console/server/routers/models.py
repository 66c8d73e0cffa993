"""The model registry: list versions, activate one (hot swap), roll back."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from fastapi import APIRouter, Depends

from smi_console.server import live
from smi_console.server.routers.deps import get_state, need
from smi_console.server.state import ConsoleState

router = APIRouter(prefix="/api", tags=["models"])


def _activate(state: ConsoleState, version: str) -> dict[str, Any]:
    entry = state.registry.activate(version)
    state.loop.submit(live.SwapModel(model_dir=entry.path))
    state.revs.models += 1
    return asdict(entry)


@router.get("/models", summary="Model versions (data hash, metrics, date) and the active one")
def list_models(state: ConsoleState = Depends(get_state)) -> dict[str, Any]:
    need(state.registry, "the model registry")
    act = state.registry.active()
    return {
        "active": None if act is None else act.version,
        "items": [asdict(v) for v in reversed(state.registry.versions())],
    }


@router.post("/models/{version}/activate", summary="Activate a version (the loop swaps models)")
def activate(version: str, state: ConsoleState = Depends(get_state)) -> dict[str, Any]:
    need(state.registry, "the model registry")
    with state.lock:
        return _activate(state, version)


@router.post("/models/rollback", summary="Activate the version before the active one")
def rollback(state: ConsoleState = Depends(get_state)) -> dict[str, Any]:
    need(state.registry, "the model registry")
    with state.lock:
        entry = state.registry.rollback()
        return _activate(state, entry.version)
