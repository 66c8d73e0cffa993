"""One demonstration run: a task, a seed, a classifier (or the oracle), the operator.

The run builds the task scene with both operator hands, places the objects for the seed,
and ticks the live loop (:class:`~smi_console.control.loop.TeleopLoop`) in simulated time.
At each tick the operator watches (:class:`~smi_console.demos.view.TaskView`); between
motions it decides the next one; during one it lets go when the robot got there or did
something else. Everything the robot does comes from the skin's commands.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.control.classifier import Classifier
from smi_console.control.commands import BaseLock, Inject, StopInject
from smi_console.control.loop import LoopConfig, TeleopLoop
from smi_console.control.mapping import MappingConfig
from smi_console.control.snapshot import Snapshot
from smi_console.data.meta import Support
from smi_console.errors import ConfigError
from smi_console.sim.scene import Scene
from smi_console.sim.task_scenes import place_objects
from smi_console.skin.frame import SIDES, Side
from smi_console.sources.sim import SimSource, build_teleop_scene

from .goals import Goal, reached
from .operator import Action, Attempt, OperatorConfig, SimulatedOperator, Verdict
from .oracle import OracleClassifier
from .task import Step, Task
from .view import Observer, TaskView

SAFETY_KINDS = ("watchdog", "malformed", "estop")
JUDGE_CLASS_AFTER_S = 0.5  # the class the robot obeyed is read from this long after touch
SPURIOUS_AFTER_S = 1.0  # commands this long after a patch was last touched are spurious


@dataclass(frozen=True)
class DemoConfig:
    """One run.

    Attributes:
        seed: the seed of the object placement, the hand's variation and sensor noise.
        support: the patches' support.
        operator: the simulated operator's habits.
        mapping: the mapping file (``None``: the packaged one).
        settle_s: the robot and the objects settle this long before the operator starts.
        base_lock: the operator locks the mobile base (the console's *Base* button) for
            every step whose goal does not move the base and frees it for those that do;
            ``False``: the base stays free throughout, and a push or pull misread at the
            landing of another motion drives the wheels (docs/demos.md).
    """

    seed: int = 0
    support: Support = "elastomer"
    operator: OperatorConfig = OperatorConfig()  # noqa: RUF009 (frozen)
    mapping: str | None = None
    settle_s: float = 0.5
    base_lock: bool = True


@dataclass(frozen=True)
class MotionRecord:
    """One contact motion the operator performed on one patch, and what came of it."""

    step: str
    t0: float
    t1: float
    side: Side
    motion: str
    verdict: Verdict
    obeyed: str  # the class that dominated the classifier's output during the motion
    misclassified: bool  # obeyed != motion
    opposite: bool  # obeyed is the motion's opposite (the same command, the other way)


@dataclass
class Trace:
    """What the robot did, at the 20 Hz command rate (for the Fig. 8 plot)."""

    t: list[float] = field(default_factory=list)
    ee: list[np.ndarray] = field(default_factory=list)  # (2, 3) world positions
    commands: list[np.ndarray] = field(default_factory=list)  # (2, 8)
    gripper: list[np.ndarray] = field(default_factory=list)  # (2,) finger openings
    wheel: list[np.ndarray] = field(default_factory=list)  # (2,) wheel commands
    step: list[int] = field(default_factory=list)


@dataclass
class DemoResult:
    """The outcome of one run."""

    task: str
    seed: int
    model: str | None  # None: the oracle classifier
    success: bool
    time_s: float  # simulated time from the start to success (or to the end)
    steps_done: int
    steps: tuple[str, ...]
    motions: list[MotionRecord]
    safety_stops: int
    failure: str | None
    trace: Trace
    spurious: int = 0  # command onsets on a patch the operator was not touching
    redos: int = 0  # times the operator went back to take hold again (Step.holds)

    @property
    def misclassified(self) -> int:
        return sum(m.misclassified for m in self.motions)

    @property
    def opposite(self) -> int:
        return sum(m.opposite for m in self.motions)

    def summary(self) -> dict[str, float | int | str | bool | None]:
        """The JSON-ready numbers of the run."""
        return {
            "task": self.task,
            "seed": self.seed,
            "model": self.model or "oracle",
            "success": self.success,
            "time_s": round(self.time_s, 2),
            "steps_done": self.steps_done,
            "steps": len(self.steps),
            "motions": len(self.motions),
            "misclassified": self.misclassified,
            "opposite": self.opposite,
            "safety_stops": self.safety_stops,
            "spurious": self.spurious,
            "spurious_per_min": round(60.0 * self.spurious / max(self.time_s, 1e-9), 2),
            "redos": self.redos,
            "failure": self.failure,
        }


def _opposite(mapping: MappingConfig, motion: str) -> str | None:
    for pos, neg in zip(mapping.positive, mapping.negative, strict=True):
        if motion == pos:
            return neg
        if motion == neg:
            return pos
    return None


class _Run:
    """The state of one run between ticks: the operator, the steps, what happened.

    It drives a loop it is given (the CLI's, built by :func:`_build`, or the console's
    live one, :mod:`smi_console.demos.live`): after each tick :meth:`observe` reads it and
    :meth:`act` makes the operator's move.
    """

    def __init__(
        self,
        task: Task,
        config: DemoConfig,
        loop: TeleopLoop,
        source: SimSource,
        oracle: OracleClassifier | None = None,
    ) -> None:
        self.task, self.config = task, config
        self.mapping = loop.config.mapping
        self.source, self.oracle, self.loop = source, oracle, loop
        self.scene = loop.scene
        self.observe_view = Observer(self.scene.model, task.bodies, task.sites, task.joints)
        self.operator = SimulatedOperator(self.mapping, config.operator)
        self.steps = task.steps()
        self._index = {s.name: i for i, s in enumerate(self.steps)}
        for i, s in enumerate(self.steps):
            if s.redo_from is not None and self._index.get(s.redo_from, i) >= i:
                raise ConfigError(
                    f"task {task.name}: step {s.name!r} redoes from {s.redo_from!r}, "
                    "which is not an earlier step"
                )
        self.redos = 0
        self._lost_since: float | None = None  # when the step's precondition last failed
        self.k = 0
        self.goal: Goal | None = None
        self.attempt: Attempt | None = None
        self.obeyed: dict[Side, np.ndarray] = {}
        self.next_decision = 0.0
        self.motions: list[MotionRecord] = []
        self.trace = Trace()
        self.spurious = 0  # onsets of commands on a patch nobody touches (self-motion)
        self._spurious_on = np.zeros(2, bool)
        self._busy_until = np.zeros(2)  # a patch's commands belong to its last motion until

    @property
    def step_name(self) -> str:
        """The current step's name (the last one once all are done)."""
        return self.steps[min(self.k, len(self.steps) - 1)].name

    def tick(self) -> tuple[Snapshot, TaskView]:
        """Tick the loop once and observe it."""
        return self.observe(self.loop.tick())

    def observe(self, snap: Snapshot) -> tuple[Snapshot, TaskView]:
        """Read the tick that made ``snap``: the view, self-motion, the trace."""
        view = self.observe_view(snap, self.scene.data)
        touched = self.source.contact_force() > 0.05
        busy = set(self.attempt.action.sides) if self.attempt is not None else set()
        for k, side in enumerate(SIDES):
            if side in busy or touched[k]:
                self._busy_until[k] = view.t + SPURIOUS_AFTER_S
            on = bool(np.any(snap.commands[k] != 0)) and view.t > self._busy_until[k]
            if on and not self._spurious_on[k]:
                self.spurious += 1
            self._spurious_on[k] = on
        if snap.seq % self.mapping.steps_per_command == 0:
            tr = self.trace
            tr.t.append(view.t)
            tr.ee.append(np.stack([view.ee[s] for s in SIDES]))
            tr.commands.append(np.array(snap.commands))
            tr.gripper.append(view.gripper.copy())
            tr.wheel.append(np.array(snap.wheel))
            tr.step.append(self.k)
        return snap, view

    def act(self, snap: Snapshot, view: TaskView) -> None:
        """The operator's move at this tick."""
        lost = self.k < len(self.steps) and self._lost(self.steps[self.k], view)
        if self.attempt is not None:
            self._watch(snap, view, lost)
            return
        if view.t < self.next_decision or self.k >= len(self.steps):
            return
        step = self.steps[self.k]
        if lost:
            self._redo(step)
            return
        if self.goal is None:
            self.goal = step.goal(view)
            self._lock_base(self.goal.base_x is None)
        if step.done(view) if step.done is not None else reached(view, self.goal):
            self.k += 1
            self.goal = None
            return
        action = self.operator.decide(view, self.goal)
        if action is None and step.done is not None:
            # there, but it has not happened (the button is not in yet): push on
            self.goal = replace(self.goal, tolerance_m=0.0, base_tolerance_m=0.0)
            action = self.operator.decide(view, self.goal)
        if action is None:
            self.next_decision = view.t + self.config.operator.settle_s
            return
        self._start(action, view)

    def _lock_base(self, locked: bool) -> None:
        """Lock the base for a goal that does not move it, free it for one that does (a
        click on the console's *Base* button; with ``base_lock`` off it stays free)."""
        locked = locked and self.config.base_lock
        if locked != self.loop.base_locked:
            self.loop.submit(BaseLock(locked))

    def _start(self, action: Action, view: TaskView) -> None:
        op = self.config.operator
        force = op.force * self.operator.touch(view, self.goal, action)
        for side, motion in zip(action.sides, action.motions, strict=True):
            self.loop.submit(Inject((side,), motion, force, 1.0, op.profile, True))
            if self.oracle is not None:
                self.oracle.performing[side] = motion
        assert self.goal is not None
        self.attempt = Attempt(action, self.goal, view, op)
        self.obeyed = {s: np.zeros(len(CLASS_SLUGS)) for s in action.sides}

    def _watch(self, snap: Snapshot, view: TaskView, lost: bool) -> None:
        attempt = self.attempt
        assert attempt is not None
        a = attempt.action
        if view.t - attempt.start.t >= JUDGE_CLASS_AFTER_S:
            for s in a.sides:
                self.obeyed[s] += snap.probs_avg[SIDES.index(s)]
        verdict = attempt.watch(view)
        step = self.steps[self.k]
        if step.done is not None and step.done(view):  # the operator sees it happen
            verdict = "done"
        elif lost:  # ... or sees the grip slip
            verdict = "lost"
        if verdict == "go":
            return
        self.release()
        for side, motion in zip(a.sides, a.motions, strict=True):
            p = self.obeyed[side]
            obeyed = CLASS_SLUGS[int(np.argmax(p))] if p.any() else motion
            self.motions.append(
                MotionRecord(
                    self.steps[self.k].name,
                    attempt.start.t,
                    view.t,
                    side,
                    motion,
                    verdict,
                    obeyed,
                    obeyed != motion,
                    obeyed == _opposite(self.mapping, motion),
                )
            )
        self.attempt = None
        self.next_decision = view.t + self.config.operator.settle_s
        if verdict == "lost":
            self._redo(step)

    def _lost(self, step: Step, view: TaskView) -> bool:
        """Whether the step's precondition has failed for the operator's ``lost_after_s``
        (the clock runs on across consecutive steps that keep the same one, as *Make
        coffee*'s last four do)."""
        if not step.lost(view):
            self._lost_since = None
            return False
        if self._lost_since is None:
            self._lost_since = view.t
        return view.t - self._lost_since >= self.config.operator.lost_after_s

    def _redo(self, step: Step) -> None:
        """Go back to the step ``step`` redoes from (its precondition failed)."""
        assert step.redo_from is not None
        self.k = self._index[step.redo_from]
        self.goal = None
        self._lost_since = None
        self.redos += 1

    def release(self) -> None:
        """Let go of the patches (the motion ends)."""
        self.loop.submit(StopInject())
        if self.oracle is not None:
            self.oracle.performing = {"left": None, "right": None}

    def drop_attempt(self, t: float) -> None:
        """Forget the motion in progress without judging it (a person took over)."""
        self.attempt = None
        self.goal = None
        self.next_decision = t + self.config.operator.settle_s

    def result(self, success: bool, failure: str | None, t0: float) -> DemoResult:
        """The run's outcome so far."""
        snap = self.loop.snapshot()
        counts = snap.safety.counts
        stops = sum(int(counts.get(k, 0)) for k in SAFETY_KINDS) + snap.ik_failures
        return DemoResult(
            task=self.task.name,
            seed=self.config.seed,
            model=snap.model,
            success=success,
            time_s=float(self.scene.time - t0),
            steps_done=self.k,
            steps=tuple(s.name for s in self.steps),
            motions=self.motions,
            safety_stops=stops,
            failure=failure,
            trace=self.trace,
            spurious=self.spurious,
            redos=self.redos,
        )


def _build(task: Task, config: DemoConfig, classifier: Classifier | None, name: str | None) -> _Run:
    """A run on a loop of its own: the task scene, both hands, the objects for the seed."""
    mapping = MappingConfig.load(config.mapping)
    scene = build_teleop_scene(config.support, seed=config.seed, task=task.scene)
    source = SimSource(scene, seed=config.seed)
    oracle = OracleClassifier(source) if classifier is None else None
    clf = classifier if classifier is not None else oracle
    loop = TeleopLoop(scene, source, clf, LoopConfig(mapping=mapping, teleop=True), model_name=name)
    place_objects(scene.model, scene.data, task.scene, np.random.default_rng(config.seed))
    return _Run(task, config, loop, source, oracle)


def run_demo(
    task: Task,
    config: DemoConfig = DemoConfig(),  # noqa: B008
    classifier: Classifier | None = None,
    model_name: str | None = None,
    on_tick: Callable[[Snapshot, TaskView, str, Scene], None] | None = None,
) -> DemoResult:
    """Run ``task`` once through the skin loop (module docstring).

    Args:
        task: the task.
        config: seed, support, operator.
        classifier: a streaming classifier; ``None`` uses the oracle (a perfect one).
        model_name: the classifier's name for the report.
        on_tick: called at every tick with the snapshot, the view, the step's name and
            the scene (recording episodes, progress).

    Raises:
        ConfigError: the task's scene cannot be built.
    """
    run = _build(task, config, classifier, model_name if classifier is not None else None)
    for _ in range(int(round(config.settle_s / 0.01))):
        run.tick()
    success, failure = False, None
    t0 = run.scene.time
    while True:
        snap, view = run.tick()
        if on_tick is not None:
            on_tick(snap, view, run.step_name, run.scene)
        if task.success(view):
            success = True
            break
        failure = task.failure(view)
        if failure is not None:
            break
        if view.t - t0 > task.time_limit_s:
            failure = f"not done within {task.time_limit_s:.0f} s"
            break
        run.act(snap, view)
    if run.attempt is not None:
        run.loop.submit(StopInject())
    return run.result(success, failure, t0)


def load_classifier(model: str | None) -> tuple[Classifier | None, str | None]:
    """The classifier of ``model`` ("default": the shipped one; "oracle" or ``None``: none,
    the runner's oracle), with its name."""
    if model in (None, "oracle"):
        return None, None
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.paths import default_model_dir

    path = default_model_dir() if model == "default" else Path(model)
    if not Path(path).exists():
        raise ConfigError(f"model {model}: no such directory (give a model folder or 'default')")
    return StreamingClassifier.load(path), "default" if model == "default" else Path(path).name
