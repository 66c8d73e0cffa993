"""The control package's live loop (:class:`~smi_console.control.loop.TeleopLoop`) as a
:class:`~smi_console.server.live.LiveLoop` for the console: its thread, its error
recovery, and building it on a frame source (:func:`build_live_loop`)."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from smi_console.control.snapshot import Snapshot
from smi_console.errors import StateConflictError, check_choice
from smi_console.server.live import (
    Command,
    EStop,
    Inject,
    LoadTask,
    ResetScene,
    RunDemo,
    StopDemo,
)
from smi_console.sim.task_scenes import TASKS, TaskName
from smi_console.sources.base import FrameSource
from smi_console.sources.spec import SourceSpec
from smi_console.worker import Worker

if TYPE_CHECKING:
    from smi_console.control.loop import TeleopLoop
    from smi_console.demos.live import LiveDemo

Rebuild = Callable[[TaskName, "TeleopLoop"], "TeleopLoop"]  # a task's scene, the old loop

log = logging.getLogger(__name__)

MAX_FAILED_TICKS = 500  # failed ticks in a row (5 s) before the adapter resets the scene
MAX_RESETS = 3  # resets in a row, each followed by failing ticks only, before it gives up


class TeleopLoopAdapter:
    """Runs a ``TeleopLoop`` on its thread, forwards commands, hands out its snapshots.

    A loop on a task scene also runs the task's demo driver
    (:class:`~smi_console.demos.live.LiveDemo`) after every tick, and its snapshots carry
    the task's status; :class:`~.live.LoadTask` rebuilds the scene for another task.

    Args:
        loop: the control loop (its thread is started and stopped through this adapter).
        rebuild: builds the loop on another task's scene from the old loop (its
            classifier carries over); ``None``: this loop cannot change scenes.
    """

    def __init__(self, loop: TeleopLoop, rebuild: Rebuild | None = None) -> None:
        self.loop = loop
        self.on_tick: Callable[[], None] | None = None  # called after every tick (publish)
        self.on_model: Callable[[mujoco.MjModel], None] | None = None  # a new scene's model
        self._rebuild = rebuild
        self._worker = Worker("smi-teleop", self._run)
        self._error: str | None = None
        self._reset_note: str | None = None  # the last reset, said beside later errors
        self.resets = 0  # scene resets after runs of failed ticks, since start
        self.demo: LiveDemo | None = None
        self._task_snap: Snapshot | None = None
        self._attach_demo()

    @property
    def task(self) -> TaskName:
        """The task whose objects the live scene holds ("none": the plain scene)."""
        return self.loop.scene.config.task

    def _attach_demo(self) -> None:
        self._task_snap = None
        if self.task == "none":
            self.demo = None
            return
        from smi_console.demos.live import LiveDemo

        self.demo = LiveDemo(self.loop, self.task)

    def load_task(self, task: TaskName) -> None:
        """Rebuild the live scene with ``task``'s objects (the classifier carries over,
        teleoperation starts off again); the 3D view is told through :attr:`on_model`.

        Raises:
            UnknownNameError: not a task scene.
            StateConflictError: this loop cannot change scenes.
        """
        check_choice("task", task, TASKS)
        if self._rebuild is None:
            raise StateConflictError("this live loop cannot change scenes (restart serve)")
        if task == self.task:
            return
        running = self._worker.running
        self._worker.stop()
        old = self.loop
        old.source.close()
        try:
            self.loop = self._rebuild(task, old)
        except BaseException:
            self.loop = self._rebuild(old.scene.config.task, old)  # back to what ran
            raise
        finally:
            self._attach_demo()
            if self.on_model is not None:
                self.on_model(self.loop.scene.model)
            if running:
                self._worker.start()

    @property
    def model(self) -> mujoco.MjModel:
        """The loop's MuJoCo model (static geometry for the 3D view)."""
        return self.loop.scene.model

    def start(self) -> None:
        """Tick the loop in real time on a thread of its own (``smi-teleop``)."""
        self._worker.start()

    def stop(self) -> None:
        """Stop the thread and wait for it, and release the frame source."""
        self._worker.stop()
        self.loop.source.close()

    @property
    def error(self) -> str | None:
        """The last unexpected error of a tick (``None`` until one fails; kept afterwards,
        as the e-stop it latched is), and the last scene reset after a run of them."""
        if self._error and self._reset_note:
            return f"{self._error}; {self._reset_note}"
        return self._error

    def _run(self, stop: threading.Event) -> None:
        """Tick in real time (the loop's own pacing and priority); an unexpected error is
        logged, latches the e-stop and is shown.

        The loop keeps ticking (a transient failure must not freeze the console). After
        ``MAX_FAILED_TICKS`` failures in a row it resets the scene (the loop's own
        :class:`~smi_console.control.commands.ResetScene`) and says so; only when
        ``MAX_RESETS`` resets in a row were followed by nothing but failures does it stop.
        """
        failed, resets = 0, 0

        def tick() -> None:
            nonlocal failed, resets
            try:
                self.loop.tick()
                failed, resets = 0, 0
            except Exception as exc:
                failed += 1
                msg = f"{type(exc).__name__}: {exc}"
                if msg != self._error:
                    log.exception("the live loop's tick failed")
                self._error = msg
                if failed == 1:
                    self.loop.submit(EStop(reason=f"live loop error: {msg}"))
                if failed < MAX_FAILED_TICKS:
                    return
                if resets >= MAX_RESETS:
                    self._error = (
                        f"the live loop stopped after {resets} scene resets did not help "
                        f"({failed} failed ticks in a row): {msg}; restart smi-console serve"
                    )
                    self._reset_note = None  # (the message says it)
                    log.error(self._error)
                    stop.set()
                    return
                failed, resets = 0, resets + 1
                self.resets += 1
                self.loop.submit(ResetScene())
                self._reset_note = (
                    f"the scene was reset after {MAX_FAILED_TICKS} failed ticks in a row "
                    f"(reset {resets} of {MAX_RESETS} before the loop gives up)"
                )
                log.error("%s: %s", self._reset_note, msg)

        def tick_and_tell() -> None:
            tick()
            demo = self.demo
            if demo is not None:
                try:
                    status = demo.after_tick(self.loop.snapshot())
                except Exception as exc:  # the demo fails, the loop goes on
                    log.exception("the demo driver failed")
                    status = replace(
                        demo.status, state="failed", message=f"{type(exc).__name__}: {exc}"
                    )
                    demo.status = status
                    demo.request_stop()
                self._task_snap = replace(self.loop.snapshot(), task=status)
            if self.on_tick is not None:
                self.on_tick()

        self.loop.run_realtime(stop, tick_and_tell)

    def submit(self, command: Command) -> None:
        """Queue the matching control intent; a task intent is the adapter's own (a
        scene change is done here and now, a demo request is queued for the driver), and
        an injection during a demo is a person taking over."""
        if isinstance(command, LoadTask):
            self.load_task(command.task)
            return
        demo = self.demo
        if isinstance(command, RunDemo | StopDemo):
            if demo is None:
                self.loop.last_error = f"{type(command).__name__}: no task is loaded"
            elif isinstance(command, RunDemo):
                demo.request_run(command.seed, resume=command.resume)
            else:
                demo.request_stop()
            return
        if isinstance(command, Inject) and demo is not None:
            demo.take_over()
        self.loop.submit(command)  # the console speaks the loop's own intents

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` skin frames."""
        return self.loop.history(n)

    def history_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n`` skin frames and which patch delivered in each."""
        return self.loop.history_with_validity(n)

    def snapshot(self) -> Snapshot:
        """The loop's latest snapshot (the one record a tick has, to the browser), with
        the task's status on a task scene."""
        demo = self.demo
        if demo is None:
            return self.loop.snapshot()
        return self._task_snap or replace(self.loop.snapshot(), task=demo.status)

    @property
    def lost_s(self) -> float:
        """Real-time lag the loop dropped after stalls (s)."""
        return self.loop.lost_s

    @property
    def stages(self) -> dict[str, dict[str, float]]:
        """The loop's stage timings (``StageTimer.summary``)."""
        return self.loop.timer.summary()

    pid: int | None = None  # the loop runs in the server's own process

    @property
    def simulation(self) -> bool:
        """There is physics behind it."""
        return True

    @property
    def source(self) -> FrameSource:
        """Where the loop's frames come from."""
        return self.loop.source


def build_live_loop(
    model_dir: str | Path | None,
    *,
    source: SourceSpec | None = None,
    support: str = "elastomer",
    seed: int = 0,
    teleop: bool = False,
    task: TaskName = "none",
) -> TeleopLoopAdapter:
    """The robot driven by ``source`` (default: the simulation with its two operator
    hands), the classifier (if given), and the loop; teleoperation starts off (a real
    robot must not move on the first touch) unless ``teleop``. ``task``: the scene holds
    that demonstration's objects (the simulated skin only)."""
    from smi_console.control.loop import LoopConfig, TeleopLoop
    from smi_console.sources.spec import open_live

    spec = source or SourceSpec("sim")
    classifier, name = None, None
    if model_dir is not None:
        from smi_console.classifier.stream import StreamingClassifier

        classifier, name = StreamingClassifier.load(model_dir), Path(model_dir).name

    def build(task: TaskName, clf, clf_name: str | None, on: bool) -> TeleopLoop:
        scene, frames = open_live(spec, support=support, seed=seed, task=task)
        try:
            return TeleopLoop(scene, frames, clf, LoopConfig(teleop=on), model_name=clf_name)
        except BaseException:
            frames.close()
            raise

    def rebuild(task: TaskName, old: TeleopLoop) -> TeleopLoop:
        return build(task, old.classifier, old.model_name, False)

    loop = build(task, classifier, name, teleop)
    return TeleopLoopAdapter(loop, rebuild if spec.kind == "sim" else None)
