"""Scenes: build the MuJoCo spec of the bench or the robot, compile it, step it, read skins.

``build_spec`` returns the *uncompiled* :class:`mujoco.MjSpec` so other modules can attach
bodies (the operator hand) before compiling; :class:`Scene` compiles it and owns
``model``/``data``. ``SceneConfig(kind="robot", task=...)`` picks a task scene of the
paper's demonstrations (:mod:`smi_console.sim.task_scenes`). Every physics step feeds the
patch readouts; every :meth:`Scene.step_frame` advances 10 ms and returns the 100 Hz frame
of each patch. MuJoCo resets a diverging simulation silently and only counts a warning, so
:meth:`Scene.step` checks the warning counters and raises :class:`SimulationError`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from smi_console.errors import ConfigError, SimulationError, check_choice
from smi_console.paths import robot_assets_dir
from smi_console.sim import names
from smi_console.sim.mounting import (
    MOUNTINGS,
    Mounting,
    MountingName,
    aim_pose,
    apply_mounting,
    mounting_for,
)
from smi_console.sim.readout import SkinReadout
from smi_console.sim.supports import SUPPORTS, apply_support, settle_supports, support_config
from smi_console.sim.task_scenes import TASKS, TaskName
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import RATE_HZ, SIDES, Side

SceneKind = Literal["bench", "robot"]
SCENE_KINDS: tuple[SceneKind, ...] = ("bench", "robot")
StepHook = Callable[[mujoco.MjData], None]


@dataclass(frozen=True)
class SceneConfig:
    """What to simulate."""

    kind: SceneKind = (
        "bench"  # "bench": one patch on a fixed mount; "robot": full robot, both patches
    )
    support: Literal["elastomer", "pla"] = "elastomer"  # patch support (smi_console.sim.supports)
    side: Side = "right"  # bench only: which patch geometry is mounted
    timestep: float = 0.001  # physics step (s); must divide the 10 ms frame period
    firmware: FirmwareConfig = field(default_factory=FirmwareConfig)  # sensor model
    seed: int = 0  # sensor-noise seed
    # "as-built": each patch a few mm/degrees off its design, drawn from the robot's
    # firmware.device_seed (smi_console.sim.mounting); "ideal": exactly as designed.
    mounting: MountingName = "as-built"
    # robot only: the objects of one of the paper's demonstrations (scene_<task>.xml,
    # smi_console.sim.task_scenes); "none": the robot on its floor (scene.xml)
    task: TaskName = "none"

    def __post_init__(self) -> None:
        check_choice("scene kind", self.kind, SCENE_KINDS)
        check_choice("task", self.task, TASKS)
        if self.task != "none" and self.kind != "robot":
            raise ConfigError(
                f"task {self.task!r} is a robot scene: use SceneConfig(kind='robot', "
                f"task={self.task!r}), or task='none' for the bench"
            )
        check_choice("support", self.support, SUPPORTS)
        check_choice("patch side", self.side, SIDES)
        check_choice("mounting", self.mounting, MOUNTINGS)
        steps = round(1.0 / (RATE_HZ * self.timestep)) if self.timestep > 0 else 0
        if steps < 1 or abs(steps * self.timestep * RATE_HZ - 1.0) > 1e-9:
            raise ConfigError(
                f"timestep must divide the 10 ms frame period (e.g. 0.001, 0.002, 0.005), got {self.timestep}"
            )

    @property
    def steps_per_frame(self) -> int:
        """Physics steps per 100 Hz frame."""
        return round(1.0 / (RATE_HZ * self.timestep))


def scene_file(config: SceneConfig) -> Path:
    """The MJCF file a scene is loaded from."""
    root = robot_assets_dir() / "smi_robot"
    if config.kind == "robot":
        return root / ("scene.xml" if config.task == "none" else f"scene_{config.task}.xml")
    return root / ("bench.xml" if config.side == "right" else "bench_left.xml")


def build_spec(config: SceneConfig = SceneConfig()) -> mujoco.MjSpec:  # noqa: B008
    """The uncompiled scene with the chosen support on every patch.

    Raises:
        SimulationError: the asset files are missing or invalid.
    """
    path = scene_file(config)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser message
        raise SimulationError(f"cannot load scene {path}: {exc}") from exc
    spec.option.timestep = config.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    for side in spec_sides(spec):
        apply_support(spec, side, config.support)
        apply_mounting(spec, side, mounting_for(config.mounting, side, config.firmware.device_seed))
    if config.task != "none":
        _complete_keys(spec)
    return spec


def _complete_keys(spec: mujoco.MjSpec) -> None:
    """Write every keyframe out to the scene's full size.

    A task scene's objects come after the robot, whose ``home`` key covers the robot only;
    MuJoCo fills the rest with ``qpos0`` (the objects as the file places them). Bodies
    attached later (the operator hands) append to the keys, so the keys must be full first.

    Raises:
        SimulationError: the spec does not compile.
    """
    try:
        model = spec.compile()
    except Exception as exc:
        raise SimulationError(f"scene does not compile: {exc}") from exc
    for k, key in enumerate(spec.keys):
        key.qpos = model.key_qpos[k].copy()
        key.qvel = model.key_qvel[k].copy()
        key.act = model.key_act[k].copy()
        key.ctrl = model.key_ctrl[k].copy()
        key.mpos = model.key_mpos[k].copy()
        key.mquat = model.key_mquat[k].copy()


def spec_sides(spec: mujoco.MjSpec) -> tuple[Side, ...]:
    """The patches present in ``spec``."""
    return tuple(s for s in SIDES if spec.body(names.patch_body(s)) is not None)


class Scene:
    """A compiled scene with its patch readouts.

    Args:
        config: what to simulate.
        spec: a spec from :func:`build_spec` (possibly with bodies attached); built from
            ``config`` when omitted.

    Raises:
        SimulationError: the spec does not compile.
    """

    def __init__(
        self, config: SceneConfig = SceneConfig(), spec: mujoco.MjSpec | None = None
    ) -> None:  # noqa: B008
        self.config = config
        self.spec = build_spec(config) if spec is None else spec
        try:
            self.model = self.spec.compile()
        except Exception as exc:
            raise SimulationError(f"scene does not compile: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        self.sides: tuple[Side, ...] = tuple(
            s
            for s in SIDES
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, names.patch_body(s)) >= 0
        )
        layer = support_config(config.support).layer
        self._readouts = {
            s: SkinReadout(self.model, s, config.firmware, seed=config.seed, layer=layer)
            for s in self.sides
        }
        self._site = {
            s: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, names.patch_site(s))
            for s in self.sides
        }
        #: each patch's mounting error (the operator aims at the designed pose)
        self.mounting: dict[Side, Mounting] = {
            s: mounting_for(config.mounting, s, config.firmware.device_seed) for s in self.sides
        }
        self._home = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
        self.reset()

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    def reset(self, seed: int | None = None) -> None:
        """Back to the ``home`` keyframe (robot) or the rest pose (bench); sensors restart.

        The patches start at their supports' rest deflection under gravity.

        Args:
            seed: new sensor-noise seed (default: keep the current one).
        """
        if self._home >= 0:
            mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        else:
            mujoco.mj_resetData(self.model, self.data)
        settle_supports(self.model, self.data, self.sides)
        for r in self._readouts.values():
            r.reset(seed)
        self._warnings = self._warning_counts()

    def step(self, n: int = 1, before_step: StepHook | None = None) -> None:
        """Advance ``n`` physics steps, feeding every patch readout each step.

        Args:
            n: number of steps.
            before_step: called with ``data`` before every step (set ``ctrl``, mocap, ...).

        Raises:
            SimulationError: MuJoCo reported a warning (e.g. bad accelerations).
        """
        m, d = self.model, self.data
        readouts = tuple(self._readouts.values())
        for _ in range(n):
            if before_step is not None:
                before_step(d)
            mujoco.mj_step(m, d)
            for r in readouts:
                r.accumulate(d)
        self._check_warnings()

    def step_frame(self, before_step: StepHook | None = None) -> dict[Side, np.ndarray]:
        """Advance one 10 ms frame period; the ``(301,)`` frame of every patch."""
        self.step(self.config.steps_per_frame, before_step)
        return {s: r.frame(self.data) for s, r in self._readouts.items()}

    def readout(self, side: str) -> SkinReadout:
        """The sensor readout of ``side``'s patch."""
        check_choice("patch side in this scene", side, self.sides)
        return self._readouts[side]  # type: ignore[index]

    def patch_pose(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """World position ``(3,)`` and rotation ``(3, 3)`` of ``side``'s patch frame."""
        check_choice("patch side in this scene", side, self.sides)
        sid = self._site[side]  # type: ignore[index]
        return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()

    def aim_patch_pose(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """The frame an operator aims at on ``side``'s patch: its designed place and turn
        on its actual surface (:func:`smi_console.sim.mounting.aim_pose`)."""
        return aim_pose(self.patch_pose(side), self.mounting[side])  # type: ignore[index]

    def _warning_counts(self) -> np.ndarray:
        return np.array([self.data.warning[i].number for i in range(mujoco.mjtWarning.mjNWARNING)])

    def _check_warnings(self) -> None:
        counts = self._warning_counts()
        new = np.flatnonzero(counts > self._warnings)
        if len(new):
            self._warnings = counts
            which = ", ".join(mujoco.mjtWarning(int(i)).name for i in new)
            raise SimulationError(
                f"MuJoCo warning {which} at t={self.data.time:.3f} s: the simulation became "
                "unstable (MuJoCo reset the state); use a smaller timestep or a softer contact"
            )
