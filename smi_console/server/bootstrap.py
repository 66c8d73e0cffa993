"""Assemble a console from command-line options: folders, models, loop, jobs, 3D view."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

from smi_console.errors import SourceError
from smi_console.paths import default_home
from smi_console.server.config import ServerConfig
from smi_console.server.console import Console
from smi_console.server.dataset import Dataset
from smi_console.server.idle import IdleLoop
from smi_console.server.jobs import TrainingJobs
from smi_console.server.loop_process import LoopStartError
from smi_console.server.registry import ModelRegistry, normalize_metrics
from smi_console.server.state import ConsoleState
from smi_console.sim.task_scenes import TaskName
from smi_console.sources.spec import SourceSpec

log = logging.getLogger(__name__)

_PKG = Path(__file__).resolve().parents[1]
# Where a model shipped with the package may live (first existing wins).
SHIPPED_MODEL_CANDIDATES: tuple[Path, ...] = (
    _PKG / "server" / "default_model",
    _PKG / "default_model",
    _PKG / "_default_model",
    _PKG.parent / "models" / "default",
)


def shipped_model_dir() -> Path | None:
    """The model that ships with the package, if this installation has one."""
    for p in SHIPPED_MODEL_CANDIDATES:
        if (p / "model.json").is_file():
            return p
    return None


def _model_metrics(folder: Path) -> dict:
    try:
        doc = json.loads((folder / "model.json").read_text())
        return normalize_metrics(dict(doc.get("metrics") or {}))
    except (OSError, ValueError):
        return {}


@dataclass(frozen=True)
class ServeOptions:
    """What ``smi-console serve`` was asked for.

    Attributes:
        config: host, ports, token, folders, rates.
        model: a model folder to register and activate, or a registry version name.
        simulate: run the robot's physics (off: an idle loop, for API work without physics).
        source: where skin frames come from (default: the simulated patches and hands).
        support: patch support of the simulated robot.
        task: a demonstration task's scene to start with ("none": the plain scene).
    """

    config: ServerConfig = ServerConfig()
    model: str | None = None
    simulate: bool = True
    source: SourceSpec = SourceSpec("sim")
    support: str = "elastomer"
    task: TaskName = "none"


def prepare_registry(models_dir: Path, model: str | None) -> ModelRegistry:
    """The registry, seeded with the shipped model on first use and ``model`` activated."""
    reg = ModelRegistry(models_dir)
    if not reg.versions():
        shipped = shipped_model_dir()
        if shipped is not None:
            entry = reg.add(shipped, copy=True, metrics=_model_metrics(shipped), note="shipped")
            reg.activate(entry.version)
    if model is not None:
        p = Path(model)
        if p.is_dir():
            from smi_console.classifier.checkpoint import load_model

            load_model(p)  # the checks every loader makes: a broken model is not registered
            entry = reg.add(p, copy=True, metrics=_model_metrics(p), note=f"from {p}")
            reg.activate(entry.version)
        else:
            reg.activate(model)  # a version name; raises listing the valid ones
    return reg


def _live_loop(opts: ServeOptions, model_dir: Path | None):
    """The live loop, in a process of its own or on a thread (``ServerConfig.loop``)."""
    if opts.config.loop == "process":
        from smi_console.server.loop_process import LoopSpec, ProcessLoop

        spec = LoopSpec(
            model_dir=None if model_dir is None else str(model_dir),
            source=opts.source,
            support=opts.support,
            task=opts.task,
        )
        return ProcessLoop(spec)
    from smi_console.server.adapter import build_live_loop

    return build_live_loop(model_dir, source=opts.source, support=opts.support, task=opts.task)


def build_console(opts: ServeOptions) -> Console:
    """Everything ``smi-console serve`` runs, built but not started."""
    cfg = opts.config
    home = default_home()
    data_dir = cfg.data_dir or home / "data"
    models_dir = cfg.models_dir or home / "models"
    registry = prepare_registry(Path(models_dir), opts.model)
    banners: list[str] = []
    active = registry.active()
    model_dir = active.path if active is not None else None
    loop = None
    if opts.simulate:
        try:
            loop = _live_loop(opts, model_dir)
        except (SourceError, LoopStartError):
            raise
        except Exception as exc:
            if model_dir is None:
                raise
            banners.append(f"Classifier disabled: model {active.version} did not load ({exc}).")
            loop = _live_loop(opts, None)
    if loop is None:
        loop = IdleLoop(reason="simulation disabled")
        banners.append("Simulation disabled (--no-sim): frames are empty.")
    state = ConsoleState(cfg, loop, dataset=Dataset(data_dir), registry=registry, banners=banners)
    if opts.source.kind == "sim" and opts.source.operator != "default":
        from smi_console.sim.operators import operator_name

        state.operator = operator_name(opts.source.operator)
    state.jobs = TrainingJobs(
        registry,
        priority=cfg.train_priority,
        threads=cfg.retrain_threads(),
        on_change=lambda: setattr(state.revs, "job", state.revs.job + 1),
    )
    scene_view = None
    if cfg.viser and hasattr(loop, "model"):
        from smi_console.server.viser_scene import SceneView

        scene_view = SceneView(
            loop.model, loop, port=cfg.viser_port, pose_hz=cfg.pose_hz, heatmap_hz=cfg.heatmap_hz
        )
        if hasattr(loop, "on_model"):  # a task's scene loaded: the 3D view draws it
            loop.on_model = scene_view.rebuild
    return Console(state, scene_view=scene_view)
