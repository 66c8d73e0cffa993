"""Where the shipped data lives, for an installed wheel and for a source checkout."""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def _locate(installed: str, source: str) -> Path:
    inside = _PKG / installed
    if inside.is_dir():
        return inside
    return _PKG.parent / source


def robot_assets_dir() -> Path:
    """The ``robot_assets/`` folder (MJCF scenes, meshes)."""
    return _locate("_robot_assets", "robot_assets")


def web_dir() -> Path:
    """The ``web/`` folder served by the console."""
    return _locate("_web", "web")


def default_home() -> Path:
    """Per-user working folder for datasets and models created on first use."""
    return Path.home() / ".smi-console"


def default_model_dir() -> Path:
    """The classifier shipped with the package (``smi_console/default_model``)."""
    return _PKG / "default_model"
