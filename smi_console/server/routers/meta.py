"""Status, patch layout and the lists the page needs to build its controls."""

from __future__ import annotations

import time

import numpy as np
from fastapi import APIRouter, Depends
from pydantic import Field

from smi_console.classes import CLASS_SLUGS, display_name
from smi_console.control.mapping import MappingConfig
from smi_console.server.colors import COLOR_STOPS, HEAT_MODALITIES
from smi_console.server.encode import COMMAND_NAMES
from smi_console.server.routers.body import Body
from smi_console.server.routers.deps import get_state
from smi_console.server.routers.errors import ERROR_RESPONSES
from smi_console.server.schemas.health import Health
from smi_console.server.schemas.meta import Layout, Meta, ViewSettings
from smi_console.server.schemas.status import Status
from smi_console.server.state import ConsoleState
from smi_console.skin.frame import CHANNELS, N_CELLS, RATE_HZ, TRAJECTORY_STEPS
from smi_console.skin.layout import CELL_RADIUS_M, patch_layout

router = APIRouter(prefix="/api", tags=["status"], responses=ERROR_RESPONSES)

OPERATORS_FALLBACK: tuple[str, ...] = ("default",)


def operator_names() -> list[str]:
    """Operator profiles the hand can play (from the generator, when it is installed)."""
    try:
        from smi_console.sim import operators  # type: ignore[attr-defined]
    except ImportError:
        return list(OPERATORS_FALLBACK)
    for attr in ("OPERATOR_NAMES", "OPERATORS", "PROFILES"):
        names = getattr(operators, attr, None)
        if names:
            return [str(n) for n in (names.keys() if isinstance(names, dict) else names)]
    return list(OPERATORS_FALLBACK)


@router.get("/health", summary="Skin health of the live source (per cell, and the stream)")
def health(state: ConsoleState = Depends(get_state)) -> Health:
    """Dead, stuck or saturated channels, noise, drift and accelerometer bias per cell over
    the last 15 s of frames, and a network stream's counters (recomputed once a second)."""
    return Health.model_validate(state.health.report())


@router.get("/status", summary="Live state, versions and what is available")
def status(state: ConsoleState = Depends(get_state)) -> Status:
    """The current view (without frames) plus server information."""
    out = state.tick_json(with_frames=False)
    out.update(state.extra_status())
    out.update(
        {
            "uptime_s": round(time.time() - state.started, 1),
            "viser_url": state.viser_url,
            "auth": state.token is not None,
            "available": {
                "store": state.dataset is not None,
                "models": state.registry is not None,
                "training": state.jobs is not None,
            },
            "last_inject": None if state.last_inject is None else state.last_inject.motion,
        }
    )
    return Status.model_validate(out)


@router.get("/meta", summary="Classes, commands, operators, rates")
def meta(state: ConsoleState = Depends(get_state)) -> Meta:
    """Constants the page builds its controls from (``operators``: the console's own
    operator first when ``serve --operator`` named one)."""
    own = [] if state.operator == "default" else [state.operator]
    return Meta(
        classes=list(CLASS_SLUGS),
        class_names=[display_name(c) for c in CLASS_SLUGS],
        commands=list(COMMAND_NAMES),
        command_saturation=[float(v) for v in MappingConfig.load().saturations],
        operators=list(dict.fromkeys([*own, *operator_names()])),
        channels=list(CHANNELS),
        rate_hz=RATE_HZ,
        trajectory_steps=TRAJECTORY_STEPS,
        heat_modalities=list(HEAT_MODALITIES),
        color_stops=[[p, list(c)] for p, c in COLOR_STOPS],
    )


@router.get("/layout", summary="Cell layout of both patches, unrolled for 2D drawing")
def layout() -> Layout:
    """Cell centres (m, patch frame as seen from outside) of the left and right patch.

    The left patch's frame has ``x`` pointing backward; drawn as seen from outside the
    robot, both patches appear with their own ``x`` to the right.
    """
    left, right = (patch_layout(side).centres[:, :2] for side in ("left", "right"))
    return Layout(
        n_cells=N_CELLS,
        cell_radius_m=CELL_RADIUS_M,
        left=np.round(left, 5).tolist(),
        right=np.round(right, 5).tolist(),
    )


class ViewRequest(Body):
    """Settings of the live views shared by every page and the 3D view."""

    modality: str = Field(description="heatmap modality: force, proximity, acceleration, combined")


@router.put("/view", summary="Set the heatmap modality of the 2D and 3D views")
def set_view(req: ViewRequest, state: ConsoleState = Depends(get_state)) -> ViewSettings:
    """Every page and the 3D view colour the patches by ``modality`` from the next frame."""
    state.set_heat_modality(req.modality)
    return ViewSettings.model_validate({"modality": req.modality})
