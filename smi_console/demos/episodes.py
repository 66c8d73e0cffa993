"""Recording a demonstration run as an episode for imitation learning
(:mod:`smi_console.episodes`): every tick's skin frames, probabilities, commands, joint
states, gripper and wheel states and object poses, and whether it succeeded."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from smi_console.control.snapshot import Snapshot
from smi_console.episodes import EpisodeMeta, EpisodeWriter
from smi_console.sim.operators import operator_name
from smi_console.sim.scene import Scene
from smi_console.skin.frame import SIDES

from .runner import DemoConfig, DemoResult
from .task import Task
from .view import TaskView

ARM_JOINTS = tuple(f"{s}_joint{i}" for s in SIDES for i in range(1, 7))
JOINTS = (*ARM_JOINTS, *(f"{s}_gripper_joint" for s in SIDES), *(f"{s}_wheel_joint" for s in SIDES))


class EpisodeRecorder:
    """An ``on_tick`` hook of :func:`~smi_console.demos.runner.run_demo` that writes the
    run into ``root`` (one episode folder, atomically, when :meth:`finish` is called)."""

    def __init__(self, root: Path, task: Task, config: DemoConfig, model: str | None) -> None:
        self.root, self.task = Path(root), task
        self.meta = EpisodeMeta(
            task=task.name,
            seed=config.seed,
            operator=operator_name(config.operator.profile),
            model=model,
            support=config.support,
            fps=100.0,
            joint_names=JOINTS,
            object_names=task.bodies,
        )
        self.writer = EpisodeWriter(self.root, self.meta)
        self._adr: tuple[np.ndarray, np.ndarray, list[int]] | None = None

    def _addresses(self, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, list[int]]:
        qpos = np.array([model.joint(n).qposadr[0] for n in JOINTS])
        qvel = np.array([model.joint(n).dofadr[0] for n in JOINTS])
        bodies = [model.body(n).id for n in self.task.bodies]
        return qpos, qvel, bodies

    def __call__(self, snap: Snapshot, view: TaskView, step: str, scene: Scene) -> None:
        if self._adr is None:
            self._adr = self._addresses(scene.model)
        qa, va, bodies = self._adr
        d = scene.data
        objects = np.array([np.r_[d.xpos[b], d.xquat[b]] for b in bodies]).reshape(-1, 7)
        self.writer.add(
            t=float(snap.t),
            frames=snap.frames,
            probs=snap.probs,
            commands=snap.commands,
            qpos=d.qpos[qa],
            qvel=d.qvel[va],
            gripper=view.gripper,
            wheels=d.qvel[va[-2:]],
            objects=objects,
            step=step,
        )

    def finish(self, result: DemoResult) -> Path:
        """Store the episode with the run's outcome."""
        return self.writer.finish(success=result.success, info=result.summary())
