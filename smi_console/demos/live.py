"""A demonstration task in the console's live loop: the simulated operator plays it on
request, a person can take over with injections at any time, success is detected.

The console's loop ticks in real time on its own thread (or process); this driver runs on
that thread, after every tick (:meth:`LiveDemo.after_tick`), so it reads and moves the
scene between ticks as the CLI's runner does (:mod:`.runner`, the same operator and the
same steps). Requests from the console (:meth:`request_run`, :meth:`request_stop`,
:meth:`take_over`) only queue; the next tick applies them.

A run starts from the home pose: the scene is reset, the objects are placed for the seed
and settle for ``settle_s``, teleoperation is switched on, then the operator begins. A
person's injection during the run is a take-over: the operator drops its motion (the
person's replaces it on the patch) and waits; :meth:`request_run` with ``resume`` hands
the task back from the step it is on. Success and failure are judged in either state.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from smi_console.control.commands import ResetScene, Teleop
from smi_console.control.snapshot import Snapshot, TaskState, TaskStatus
from smi_console.errors import StateConflictError
from smi_console.sim.task_scenes import place_objects

from .operator import OperatorConfig
from .runner import DemoConfig, _Run
from .tasks import get_task

if TYPE_CHECKING:
    from smi_console.control.loop import TeleopLoop

AFTER_STEPS_S = 3.0  # the task must hold this long after the last step, or the run failed
Request = tuple[Literal["run", "resume", "stop", "take-over"], int]


class LiveDemo:
    """Drives ``task`` in ``loop`` when asked (module docstring).

    Args:
        loop: the console's live loop; its scene must hold the task's objects and its
            frame source must be the simulated one (the operator acts through its hands).
        task: the task's name (:data:`~smi_console.demos.tasks.TASK_NAMES`).
        operator: the simulated operator's habits.
    """

    def __init__(
        self,
        loop: TeleopLoop,
        task: str,
        operator: OperatorConfig = OperatorConfig(),  # noqa: B008 (frozen)
    ) -> None:
        self.loop = loop
        self.name = task
        self.operator = operator
        first = get_task(task)
        if loop.scene.config.task != first.scene:
            raise StateConflictError(
                f"the live scene holds {loop.scene.config.task!r}, not the {task} task's "
                f"objects: load the {task} task first"
            )
        self._requests: deque[Request] = deque()
        self._run: _Run | None = None
        self._phase: Literal["idle", "reset", "settle", "run"] = "idle"
        self._settle_until = 0.0
        self._t0 = 0.0
        self._all_done_at: float | None = None  # when the operator ran out of steps
        steps = first.steps()
        self.status = TaskStatus(
            task=task,
            title=first.title,
            step=steps[0].name,
            steps=len(steps),
            message="press Run demo: the simulated operator performs the task through the skin",
        )

    # --- requests (any thread) -------------------------------------------------------

    def request_run(self, seed: int = 0, *, resume: bool = False) -> None:
        """Start a run from the home pose with ``seed``'s placement, or (``resume``) hand
        a taken-over run back to the operator."""
        self._requests.append(("resume" if resume else "run", int(seed)))

    def request_stop(self) -> None:
        """Stop the operator; the scene stays as it is."""
        self._requests.append(("stop", 0))

    def take_over(self) -> None:
        """A person injected a motion: the operator lets them work."""
        self._requests.append(("take-over", 0))

    # --- the loop's thread -----------------------------------------------------------

    def after_tick(self, snap: Snapshot) -> TaskStatus:
        """The operator's move at this tick, then the queued requests (a run's reset is
        applied by the next tick, so the objects are placed after it); the new status."""
        self._advance(snap)
        while self._requests:
            self._apply(*self._requests.popleft(), snap)
        return self.status

    def _advance(self, snap: Snapshot) -> None:
        if self._phase == "reset":  # the reset ran in this tick: place the objects now
            scene = self.loop.scene
            seed = self.status.seed
            place_objects(scene.model, scene.data, self.name, np.random.default_rng(seed))
            self._settle_until = scene.time + DemoConfig().settle_s
            self._phase = "settle"
        elif self._phase == "settle" and self.loop.scene.time >= self._settle_until:
            self._phase = "run"
            self._t0 = self.loop.scene.time
            self._set("running", message="")
        elif self._phase == "run" and self._run is not None:
            self._step(snap)

    def _apply(self, kind: str, seed: int, snap: Snapshot) -> None:
        state = self.status.state
        if kind == "run":
            if snap.model is None:
                self._set("loaded", message="no classifier is active: activate a model first")
                return
            if not hasattr(self.loop.source, "contact_force"):
                self._set("loaded", message="the demo needs the simulated skin (--source sim)")
                return
            if self._run is not None and self._run.attempt is not None:
                self._run.release()
            task = get_task(self.name)  # a fresh one: tasks keep state during a run
            config = DemoConfig(seed=seed, operator=self.operator)
            self._run = _Run(task, config, self.loop, self.loop.source)  # type: ignore[arg-type]
            self.loop.submit(ResetScene())
            self.loop.submit(Teleop(enabled=True))
            self._phase = "reset"
            self._all_done_at = None
            self.status = replace(
                self.status,
                state="starting",
                seed=seed,
                step=self._run.step_name,
                step_index=0,
                elapsed_s=0.0,
                motions=0,
                misread=0,
                redos=0,
                message=f"placing the objects (seed {seed}) and settling",
            )
        elif kind == "resume" and state == "taken-over" and self._run is not None:
            self.loop.submit(Teleop(enabled=True))
            self._phase = "run"
            self._set("running", message="")
        elif kind == "stop" and self._run is not None and state in ("starting", "running"):
            if self._run.attempt is not None:
                self._run.release()
            self._phase = "idle"
            self._set("loaded", message="stopped; Run demo starts again from the home pose")
        elif kind == "take-over" and state == "running" and self._run is not None:
            self._run.drop_attempt(snap.t)
            self._set("taken-over", message="a person is driving: Resume hands the task back")

    def _step(self, snap: Snapshot) -> None:
        run = self._run
        assert run is not None
        snap, view = run.observe(snap)
        state = self.status.state
        if run.task.success(view):
            if run.attempt is not None:
                run.release()
            self._phase = "idle"
            self._set("success", message="done")
            return
        failure = run.task.failure(view)
        elapsed = self.loop.scene.time - self._t0
        if failure is None and elapsed > run.task.time_limit_s:
            failure = f"not done within {run.task.time_limit_s:.0f} s"
        if run.k < len(run.steps):
            self._all_done_at = None
        elif self._all_done_at is None:
            self._all_done_at = view.t
        elif failure is None and view.t - self._all_done_at > AFTER_STEPS_S:
            failure = (
                "the operator did every step but the task's test does not hold "
                f"({run.task.title}): take over with Inject, or Run demo again"
            )
        if failure is not None:
            if run.attempt is not None:
                run.release()
            self._phase = "idle"
            self._set("failed", message=failure)
            return
        if state == "running":
            run.act(snap, view)
        self._set(state)

    def _set(self, state: TaskState, *, message: str | None = None) -> None:
        run = self._run
        fields: dict = {"state": state}
        if message is not None:
            fields["message"] = message
        if run is not None:
            fields.update(
                step=run.step_name,
                step_index=min(run.k, len(run.steps)),
                elapsed_s=round(max(0.0, self.loop.scene.time - self._t0), 2)
                if self._phase != "settle"
                else 0.0,
                motions=len(run.motions),
                misread=sum(m.misclassified for m in run.motions),
                redos=run.redos,
            )
        self.status = replace(self.status, **fields)
