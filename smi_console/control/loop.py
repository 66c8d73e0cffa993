"""The live loop: one object owns the MuJoCo state and runs the whole chain.

Rates: physics at the scene's timestep (1 kHz by default), skin frames and inference at
100 Hz (one :meth:`TeleopLoop.tick`), commands at the mapping's rate (20 Hz: every 5th
tick), IK every ``ik_every`` ticks (default every tick, 100 Hz, tracking the latest
command). Order within a tick:

1. apply queued intents (:mod:`.commands`) - the only way other threads change anything;
2. the source moves its hands (``begin``), physics advances 10 ms;
3. sensing: the source's frame, checked by the safety layer (watchdog, malformed);
4. inference: the classifier steps both patches;
5. mapping: the window average and, on command ticks, eqs. 9-10 then the safety gate;
6. IK / wheels / grippers: targets to the robot's actuators;
7. publish an immutable :class:`~.snapshot.Snapshot`.

:meth:`run` ticks as fast as possible (tests, benchmarks, scripted teleop) or in real
time; :meth:`start`/:meth:`stop` run it in real time on a thread of its own.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smi_console.classes import CLASS_SLUGS, NO_TOUCH
from smi_console.errors import ConfigError, SmiError
from smi_console.skin.frame import FRAME_SHAPE, SIDES
from smi_console.sources.base import FrameSource
from smi_console.worker import Worker

from .actuation import RobotActuators
from .classifier import Classifier
from .commands import (
    BaseLock,
    EStop,
    Inject,
    Intent,
    Poke,
    Release,
    ResetScene,
    StopInject,
    SwapModel,
    Teleop,
)
from .force import pseudo_force_vector
from .frames import twists_in_base
from .history import FrameRing
from .ik import DualArmIK, IKConfig
from .latency import LatencyMeter
from .mapping import COMMAND_NAMES, N_COMMANDS, Mapper, MappingConfig
from .safety import SafetyConfig, SafetyMonitor
from .snapshot import Snapshot, compose, frozen
from .timing import Clock, Pacer, StageTimer, raise_thread_priority

FRAME_S = 0.01
_BASE = (COMMAND_NAMES.index("wheel"),)  # the commands a base lock holds at zero
Drive = Callable[[float], np.ndarray]  # loop time (s) -> (2, 8) commands the robot obeys


@dataclass(frozen=True)
class LoopConfig:
    """How the live loop runs.

    Attributes:
        mapping: gains, deadzones, saturations and the class table.
        safety: stops, watchdog, e-stop and limits.
        ik: arm IK weights and limits.
        ik_every: run the IK every this many 100 Hz ticks.
        teleop: teleoperation enabled at start.
        base_locked: the mobile base locked at start (wheel commands not applied).
        onset_force_n: contact onset for the latency measure: total force crossing this (N).
        max_lag_s: in real time, a loop this far behind wall time drops the lag (counted
            in ``lost_s``) instead of catching up by ticking without waiting.
        priority: niceness the real-time thread asks for (-20..19; below 0 needs
            ``CAP_SYS_NICE`` or root, and without it the thread keeps the process's own).
        history: skin frames kept for :meth:`TeleopLoop.history`.
        timing_clock: stage timings in ``wall`` time (latency) or thread ``cpu`` time (cost).
    """

    mapping: MappingConfig = field(default_factory=MappingConfig.load)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    ik: IKConfig = field(default_factory=IKConfig)
    ik_every: int = 1
    teleop: bool = True
    base_locked: bool = False
    onset_force_n: float = 0.5
    max_lag_s: float = 0.1
    priority: int = -10
    history: int = 1500
    timing_clock: Clock = "wall"

    def __post_init__(self) -> None:
        if self.ik_every < 1:
            raise ConfigError(f"ik_every must be >= 1 tick, got {self.ik_every}")
        if not self.max_lag_s > 0:
            raise ConfigError(f"max_lag_s must be > 0 s, got {self.max_lag_s}")
        if not -20 <= self.priority <= 19:
            raise ConfigError(f"priority (niceness) must lie in [-20, 19], got {self.priority}")


class TeleopLoop:
    """Physics, skin, classifier, mapping, safety and IK in one loop (module docstring).

    Args:
        scene: a robot scene (``smi_console.sim.scene.Scene``), stepped only by this loop.
        source: where frames come from (:mod:`smi_console.sources`).
        classifier: a streaming classifier, or ``None`` (then nothing moves).
        config: rates, gains and limits.
        model_name: shown in snapshots.
        drive: if given, the robot obeys ``drive(t)`` (``(2, 8)`` commands, rows left,
            right) instead of the skin's commands, which are still computed, gated and
            published (benches of the robot's own motion; it bypasses the safety layer).
    """

    def __init__(
        self,
        scene,
        source: FrameSource,
        classifier: Classifier | None = None,
        config: LoopConfig | None = None,
        model_name: str | None = None,
        *,
        drive: Drive | None = None,
    ) -> None:
        self.config = cfg = config or LoopConfig()
        self.drive = drive
        self.scene = scene
        self.source = source
        self.sides = SIDES
        self.timer = StageTimer(clock=cfg.timing_clock)
        self.safety = SafetyMonitor(cfg.safety)
        self.actuators = RobotActuators(scene.model)
        self._intents: queue.SimpleQueue[Intent] = queue.SimpleQueue()
        self._history = FrameRing(cfg.history)  # ticks with a good frame
        self._worker = Worker("smi-teleop", self.run_realtime)
        self.teleop = cfg.teleop
        self.base_locked = cfg.base_locked
        self.last_error = ""
        self.pacer = Pacer(FRAME_S, cfg.max_lag_s)
        self.priority: int | None = None  # the real-time thread's niceness, once started
        self.latency = LatencyMeter(cfg.onset_force_n)
        self.latencies = self.latency.samples  # side -> contact-to-command latencies (ms)
        self._set_classifier(classifier, model_name)
        self.scene.reset()
        self.ik = DualArmIK(scene.model, scene.data, cfg.ik, self.sides)
        self._reset_state()

    # -- public API --------------------------------------------------------------------
    def submit(self, intent: Intent) -> None:
        """Queue an intent for the next tick (thread-safe, never blocks)."""
        self._intents.put(intent)

    def snapshot(self) -> Snapshot:
        """The latest published snapshot."""
        return self._snapshot

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` skin frames, ``(k, 2, 301)`` with ``k <= n``, oldest first."""
        return self._history.last(n)

    def history_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n`` frames and ``(k, 2)`` which patch delivered in each (a patch
        that did not repeats its last values there)."""
        return self._history.last_with_validity(n)

    def run(self, duration_s: float, realtime: bool = False) -> Snapshot:
        """Tick for ``duration_s`` simulated seconds (as fast as possible unless ``realtime``)."""
        n = int(round(duration_s / FRAME_S))
        self.pacer.restart()
        for _ in range(n):
            self.tick()
            if realtime:
                self.pacer.wait()
        return self._snapshot

    def run_realtime(self, stop: threading.Event, tick: Callable[[], object] | None = None) -> None:
        """Tick in real time on the calling thread until ``stop`` is set.

        The thread first asks for ``LoopConfig.priority`` (see
        :func:`~.timing.raise_thread_priority`); :attr:`pacer` keeps simulated time locked
        to wall time (late ticks are caught up, stalls beyond ``max_lag_s`` dropped and
        counted). ``tick`` replaces :meth:`tick` (the server wraps it to report errors).
        """
        self.priority = raise_thread_priority(self.config.priority)
        step = tick or self.tick
        self.pacer.restart()
        while not stop.is_set():
            step()
            self.pacer.wait(stop.wait)

    @property
    def lost_s(self) -> float:
        """Real-time lag dropped after stalls, in seconds (see :class:`~.timing.Pacer`)."""
        return self.pacer.lost_s

    def start(self) -> None:
        """Tick in real time on a thread of its own until :meth:`stop`."""
        self._worker.start()

    def stop(self) -> None:
        """Stop the thread started by :meth:`start` and wait for it."""
        self._worker.stop()

    def close(self) -> None:
        """Stop, and release the source (its socket, thread or file)."""
        self.stop()
        self.source.close()

    # -- state -------------------------------------------------------------------------
    def _set_classifier(self, classifier: Classifier | None, name: str | None) -> None:
        self.classifier = classifier
        self.model_name = name if classifier is not None else None
        self.classes = tuple(getattr(classifier, "classes", CLASS_SLUGS))
        self.mapper = Mapper(self.config.mapping, self.classes)
        self._no_touch = np.zeros(len(self.classes))
        if NO_TOUCH in self.classes:
            self._no_touch[self.classes.index(NO_TOUCH)] = 1.0

    def _reset_state(self) -> None:
        t = self.scene.time
        self.source.reset()
        self.ik.reset(self.scene.data.qpos)
        self.actuators.hold(self.scene.data, self.ik.q)
        if self.classifier is not None:
            self.classifier.reset()
        self.mapper.reset()
        self.safety.reset(t)
        self.seq = 0
        self.commands_raw = np.zeros((2, N_COMMANDS))
        self.commands = np.zeros((2, N_COMMANDS))
        self.probs: np.ndarray | None = None
        self.frames = np.zeros(FRAME_SHAPE, np.float32)
        self.frame_ok = False
        self.frame_valid = (False, False)
        self.frame_stamp: float | None = None
        self.frame_seq: int | None = None
        self._contact: np.ndarray | None = None
        self._side_seen = np.full(2, t)  # loop time each patch last delivered
        self.ft = np.zeros((2, 3))
        self._ik_result = None
        self.latency.reset()
        self._rtf_mark = (time.perf_counter(), t)
        self.rtf = 0.0
        self._snapshot = self._publish()

    def _apply(self, intent: Intent, t: float) -> None:
        if isinstance(intent, EStop):
            self.safety.estop(t, intent.reason)
        elif isinstance(intent, Release):
            self.safety.release(t)
        elif isinstance(intent, Teleop):
            self.teleop = bool(intent.enabled)
        elif isinstance(intent, BaseLock):
            self.base_locked = bool(intent.locked)
        elif isinstance(intent, ResetScene):
            self.scene.reset()
            self._reset_state()
        elif isinstance(intent, SwapModel):
            clf, name = intent.classifier, intent.name
            if clf is None and intent.model_dir is not None:
                from smi_console.classifier.stream import StreamingClassifier

                clf = StreamingClassifier.load(intent.model_dir)
                name = name or Path(intent.model_dir).name
            self._set_classifier(clf, name)
        elif isinstance(intent, Inject | StopInject | Poke):
            if not self.source.handle(intent, t):
                raise SmiError(f"the frame source cannot perform {type(intent).__name__}")

    def _drain(self, t: float) -> None:
        while True:
            try:
                intent = self._intents.get_nowait()
            except queue.Empty:
                return
            try:
                self._apply(intent, t)
            except SmiError as exc:  # a bad intent must not stop the loop
                self.last_error = f"{type(intent).__name__}: {exc}"

    # -- the tick ----------------------------------------------------------------------
    def tick(self) -> Snapshot:
        """One 100 Hz tick (see the module docstring); returns the new snapshot."""
        timer = self.timer
        self._drain(self.scene.time)
        self.source.begin(self.scene.time)
        with timer.stage("physics"):
            self.scene.step(self.scene.config.steps_per_frame)
        t = self.scene.time
        self.seq += 1
        with timer.stage("sensing"):
            got = self.source.read(t)
            frames = self.safety.frame(None if got is None else got.values, t)
            self.frame_ok = frames is not None
            if frames is not None:
                self.frames = frames
                self._history.push(frames, got.valid)
            if got is not None and frames is not None:
                self.frame_valid = got.valid
                self.frame_stamp, self.frame_seq = got.stamp, got.seq
                self._contact = got.contact_force
                self._side_seen[np.asarray(got.valid, bool)] = t
            else:
                self.frame_valid = (False, False)
        with timer.stage("inference"):
            if frames is not None and self.classifier is not None:
                self.probs = np.asarray(self.classifier.step(frames), dtype=np.float64)
            elif frames is not None:
                self.probs = None
        with timer.stage("mapping"):
            if frames is not None:
                self.ft = np.stack([pseudo_force_vector(frames[k], s) for k, s in enumerate(SIDES)])
                probs = self.probs if self.probs is not None else np.stack([self._no_touch] * 2)
                self.mapper.push(probs, np.linalg.norm(self.ft, axis=1))
            if self.seq % self.config.mapping.steps_per_command == 0 or self._must_stop(t):
                self._command_tick(t)
        with timer.stage("ik"):
            if self.seq % self.config.ik_every == 0:
                self._actuate()
        self._latency(t)
        with timer.stage("publish"):
            self._snapshot = self._publish()
        return self._snapshot

    def _must_stop(self, t: float) -> bool:
        """Whether commands still move that must stop now, not at the next 20 Hz command
        tick: a stalled source (the watchdog), a latched e-stop, a patch gone silent."""
        if self.safety.overdue(t):
            return True
        moving = np.any(self.commands != 0, axis=1)
        if not moving.any():
            return False
        return self.safety.estopped or bool(np.any(moving & ~self._fresh(t)))

    def _fresh(self, t: float) -> np.ndarray:
        """``(2,)`` whether each patch delivered within the watchdog's timeout."""
        return t - self._side_seen <= self.config.safety.watchdog_timeout_s + 1e-9

    def _command_tick(self, t: float) -> None:
        self.commands_raw = self.mapper.command()
        probs, force = self.mapper.averaged()
        gated = self.safety.gate(
            self.commands_raw,
            t,
            probs @ self._no_touch,
            force,
            self._fresh(t),
            locked=_BASE if self.base_locked else (),
        )
        self.commands = gated if self.teleop else np.zeros_like(gated)

    def _actuate(self) -> None:
        dt = FRAME_S * self.config.ik_every
        commands = self.commands if self.drive is None else self.drive(self.scene.time)
        twists = twists_in_base(commands, self.sides)
        self._ik_result = self.ik.step(twists, dt)
        self.timer.add("ik_solve", self._ik_result.solve_s)  # wall time of the QP step alone
        self.actuators.apply(self.scene.data, self._ik_result.q, commands, dt)

    def _latency(self, t: float) -> None:
        known = self._contact  # the source's true contact force, where it knows it
        total = known if known is not None else np.linalg.norm(self.ft, axis=1)
        self.latency.update(t, total, self.commands)

    def _publish(self) -> Snapshot:
        wall = time.perf_counter()
        w0, t0 = self._rtf_mark
        if wall - w0 >= 1.0:
            self.rtf = (self.scene.time - t0) / (wall - w0)
            self._rtf_mark = (wall, self.scene.time)
        data = self.scene.data
        base = self.actuators.base_pose(data)
        res = self._ik_result
        probs_avg, _ = self.mapper.averaged()
        return Snapshot(
            seq=self.seq,
            t=self.scene.time,
            frames=frozen(self.frames),
            frame_ok=self.frame_ok,
            frame_valid=self.frame_valid,
            frame_stamp=self.frame_stamp,
            frame_seq=self.frame_seq,
            probs=frozen(self.probs),
            probs_avg=frozen(probs_avg),
            classes=self.classes,
            ft=frozen(self.ft),
            commands_raw=frozen(self.commands_raw),
            commands=frozen(self.commands),
            teleop=self.teleop,
            base_locked=self.base_locked,
            safety=self.safety.state(),
            ik_ok=True if res is None else res.ok,
            ik_message="" if res is None else res.message,
            ik_failures=self.ik.failures,
            arm_q=frozen(self.ik.q),
            gripper=frozen(self.actuators.gripper_target),
            wheel=frozen(self.actuators.wheel_target),
            ee={s: self.actuators.site_pose(data, f"{s}_ee") for s in self.sides},
            targets={s: compose(base, self.ik.target(s).wxyz_xyz) for s in self.sides},
            base=base,
            xpos=frozen(data.xpos),
            xquat=frozen(data.xquat),
            timings_ms={k: v * 1e3 for k, v in self.timer.last.items()},
            rtf=self.rtf,
            latency_ms=dict(self.latency.last),
            source=self.source.status(),
            model=self.model_name,
            last_error=self.last_error,
        )
