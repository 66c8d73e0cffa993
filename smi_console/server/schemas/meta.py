"""Answers of the constants routes (classes, layout) and of the shared view settings."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, Field

from smi_console.server.colors import HeatModality

# Bounded lists rather than tuples (see schemas/live.py).
Rgb = Annotated[list[int], Field(min_length=3, max_length=3)]
ColorStop = Annotated[list[float | Rgb], Field(min_length=2, max_length=2)]  # position, rgb
CellCentre = Annotated[list[float], Field(min_length=2, max_length=2)]  # x, y


class Meta(BaseModel):
    """Constants the page builds its controls from."""

    classes: list[str] = Field(description="the 17 class slugs, in class order")
    class_names: list[str] = Field(description="their display names")
    commands: list[str] = Field(description="names of the 8 mapped commands")
    command_saturation: list[float] = Field(
        description="per command, the largest magnitude the mapping sends (the gauges' scale)"
    )
    operators: list[str] = Field(description="operator profiles the hand can play")
    channels: list[str] = Field(description="the 7 channels of a cell")
    rate_hz: float = Field(description="tick rate of the live loop")
    trajectory_steps: int = Field(description="frames of one trajectory")
    heat_modalities: list[HeatModality]
    color_stops: list[ColorStop] = Field(
        description="(position in [0, 1], (r, g, b)) stops of the heatmap colours"
    )


class Layout(BaseModel):
    """Cell centres of both patches (m, patch frame as seen from outside)."""

    n_cells: int
    cell_radius_m: float = Field(description="circumradius of a drawn cell")
    left: list[CellCentre] = Field(description="(x, y) of each cell of the left patch")
    right: list[CellCentre] = Field(description="(x, y) of each cell of the right patch")


class ViewSettings(BaseModel):
    """Settings of the live views shared by every page and the 3D view."""

    modality: HeatModality = Field(description="what the heatmaps show")
