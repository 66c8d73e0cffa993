"""Scripted teleoperation: injected contact motions, the live chain, a JSON summary.

A script is JSON: a list of steps (or ``{"steps": [...], "gap": s}``); a step is::

    {"patch": "right" | "left" | "both", "motion": "<class slug>", "duration": 2.0,
     "force": 1.0, "operator": "alice"}

``force`` is the force level (1 = the operator's nominal force). Each step injects the
motion, runs the loop for ``duration`` seconds, then lets go for ``gap`` seconds (default
0.5) before the next one. ``{"pause": 1.0}`` just waits.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smi_console.classes import class_index
from smi_console.errors import ConfigError, check_choice

from .commands import Inject, StopInject
from .loop import TeleopLoop
from .snapshot import Snapshot

PATCHES = ("left", "right", "both")


@dataclass(frozen=True)
class ScriptStep:
    """One line of a script (``motion`` ``None``: a pause)."""

    sides: tuple[str, ...]  # patches touched
    motion: str | None  # class slug, None for a pause
    duration: float  # seconds
    force: float = 1.0  # force level
    operator: str = "default"  # operator profile


def parse_script(doc: Any) -> tuple[list[ScriptStep], float]:
    """Validate a script document; returns its steps and the gap between them (s)."""
    gap = 0.5
    if isinstance(doc, dict):
        gap = float(doc.get("gap", gap))
        doc = doc.get("steps")
    if not isinstance(doc, list) or not doc:
        raise ConfigError('a teleop script is a non-empty JSON list of steps (or {"steps": [...]})')
    steps = []
    for i, item in enumerate(doc):
        if not isinstance(item, dict):
            raise ConfigError(f"script step {i}: expected an object, got {item!r}")
        if "pause" in item:
            steps.append(ScriptStep((), None, float(item["pause"])))
            continue
        patch = check_choice("patch", str(item.get("patch", "right")), PATCHES)
        motion = str(item.get("motion", ""))
        class_index(motion)
        duration = float(item.get("duration", 2.0))
        if not 0 < duration <= 60:
            raise ConfigError(f"script step {i}: duration must be in (0, 60] s, got {duration}")
        sides = ("left", "right") if patch == "both" else (patch,)
        force = float(item.get("force", 1.0))
        if not 0 < force <= 3:
            raise ConfigError(f"script step {i}: force level must be in (0, 3], got {force}")
        steps.append(
            ScriptStep(sides, motion, duration, force, str(item.get("operator", "default")))
        )
    return steps, gap


def load_script(path: str | Path) -> tuple[list[ScriptStep], float]:
    """Read and validate a script file."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"cannot read teleop script {path}: {exc}") from exc
    return parse_script(doc)


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _sample(s: Snapshot) -> dict[str, Any]:
    return {
        "t": round(s.t, 3),
        "probs": None if s.probs_avg is None else np.round(s.probs_avg, 4).tolist(),
        "commands": np.round(s.commands, 5).tolist(),
        "ee": [np.round(s.ee[side][0], 5).tolist() for side in ("left", "right")],
        "gripper": np.round(s.gripper, 5).tolist(),
        "wheel": np.round(s.wheel, 4).tolist(),
        "base": np.round(s.base[0], 5).tolist() + [round(_yaw(s.base[1]), 5)],
    }


def _step_summary(step: ScriptStep, start: Snapshot, samples: list[Snapshot]) -> dict[str, Any]:
    end = samples[-1]
    probs = np.mean([s.probs_avg for s in samples], axis=0)
    cmds = np.mean([s.commands for s in samples], axis=0)
    classes = end.classes
    return {
        "patch": "both" if len(step.sides) == 2 else (step.sides[0] if step.sides else None),
        "motion": step.motion,
        "t0": round(start.t, 3),
        "t1": round(end.t, 3),
        "predicted": [classes[int(np.argmax(p))] for p in probs],
        "mean_probs": np.round(probs, 4).tolist(),
        "mean_commands": np.round(cmds, 5).tolist(),
        "ee_displacement": [
            np.round(end.ee[s][0] - start.ee[s][0], 5).tolist() for s in ("left", "right")
        ],
        "gripper_change": np.round(end.gripper - start.gripper, 5).tolist(),
        "base_displacement": np.round(end.base[0] - start.base[0], 5).tolist(),
        "base_yaw_change": round(_yaw(end.base[1]) - _yaw(start.base[1]), 5),
    }


def run_script(
    loop: TeleopLoop, steps: list[ScriptStep], gap: float = 0.5, realtime: bool = False
) -> dict[str, Any]:
    """Perform ``steps`` on ``loop``; returns the JSON-ready summary."""
    trajectory: list[dict[str, Any]] = []
    summaries = []
    every = loop.config.mapping.steps_per_command
    for step in steps:
        if step.motion is not None:
            loop.submit(Inject(step.sides, step.motion, step.force, step.duration, step.operator))
        start = loop.tick()
        samples = [start]
        for k in range(int(round(step.duration / 0.01)) - 1):
            s = loop.run(0.01, realtime)
            samples.append(s)
            if k % every == 0:
                trajectory.append(_sample(s))
        summaries.append(_step_summary(step, start, samples))
        loop.submit(StopInject())
        for k in range(int(round(gap / 0.01))):
            s = loop.run(0.01, realtime)
            if k % every == 0:
                trajectory.append(_sample(s))
    snap = loop.snapshot()
    lat = [v for side in loop.latencies.values() for v in side]
    return {
        "model": snap.model,
        "classes": list(snap.classes),
        "steps": summaries,
        "trajectory": trajectory,
        "safety": {
            "counts": snap.safety.counts,
            "events": [
                {"t": round(e.t, 3), "kind": e.kind, "detail": e.detail} for e in loop.safety.events
            ],
            "ik_failures": snap.ik_failures,
        },
        "timing": loop.timer.summary(),
        "latency_ms": {
            "samples": len(lat),
            "median": float(np.median(lat)) if lat else None,
            "max": float(np.max(lat)) if lat else None,
        },
        "rtf": snap.rtf,
    }
