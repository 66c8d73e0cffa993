"""The live loop in a process of its own, so that the server's threads do not share its
interpreter lock (the console's default; ``ServerConfig.loop = "process"``).

On 2 cores the server's Python threads (the 3D view's publisher, viser, the HTTP server,
the websocket relay) and the loop need more than one interpreter lock gives: with three
browser clients and a retrain the loop in the server's process fell to 0.53-0.99 of real
time (docs/console.md, the soak). Here the loop runs in a spawned child, the same
:class:`~.adapter.TeleopLoopAdapter` (real time, error recovery) on the same
:func:`~.adapter.build_live_loop`; this class is its :class:`~.live.LiveLoop` in the server:

- intents go to the child through a queue (a ``SwapModel`` travels as its folder: the
  child loads it beside its loop, then swaps in the loaded model at a tick boundary);
- the child sends every tick's :class:`~smi_console.control.snapshot.Snapshot` (about
  9 KB pickled) with its error state; a receiver thread here keeps the latest one and the
  frame history the recorder reads;
- the child ends with its server: it checks the server's pid twice a second.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import queue
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from smi_console.control.history import FrameRing
from smi_console.control.snapshot import Snapshot
from smi_console.errors import ModelError, SmiError, SourceError
from smi_console.server.live import Command, SwapModel
from smi_console.sim.task_scenes import TaskName
from smi_console.sources.spec import SourceSpec
from smi_console.worker import Worker

log = logging.getLogger(__name__)

START_TIMEOUT_S = 180.0  # building the scene and loading torch in a spawned child
STOP_TIMEOUT_S = 10.0
STAGES_EVERY = 100  # ticks between the stage-timing summaries the child sends


@dataclass(frozen=True)
class LoopSpec:
    """What the child builds (:func:`~.adapter.build_live_loop`'s arguments).

    Attributes:
        model_dir: the classifier's folder (``None``: off).
        source: where skin frames come from.
        support: patch support of the simulated robot.
        seed: the simulated operator's and the sensors' seed.
        history: frames kept here for recording.
        teleop: teleoperation enabled at start (the console starts with it off).
        task: the demonstration whose objects the scene holds at start ("none": none).
    """

    model_dir: str | None = None
    source: SourceSpec = field(default_factory=lambda: SourceSpec("sim"))
    support: str = "elastomer"
    seed: int = 0
    history: int = 1500
    teleop: bool = False
    task: TaskName = "none"


class _Start:
    """Begin ticking in real time."""


class _Stop:
    """Stop ticking, release the source, end the process."""


def _child(spec: LoopSpec, intents: mp.Queue, out: mp.Queue, server_pid: int) -> None:
    """The child process: build the loop, tell the server, tick until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the server's; it stops us
    from smi_console.server.adapter import build_live_loop

    try:
        adapter = build_live_loop(
            spec.model_dir,
            source=spec.source,
            support=spec.support,
            seed=spec.seed,
            teleop=spec.teleop,
            task=spec.task,
        )
    except BaseException as exc:  # the server raises it as one clear error
        out.put(("failed", type(exc).__name__, str(exc)))
        return
    out.put(("ready", adapter.model, adapter.snapshot()))
    out.cancel_join_thread()  # at exit, do not wait to flush ticks nobody may read any more
    count = 0

    def publish() -> None:
        nonlocal count
        count += 1
        stages = adapter.loop.timer.summary() if count % STAGES_EVERY == 0 else None
        out.put(("tick", adapter.snapshot(), adapter.error, adapter.lost_s, adapter.resets, stages))

    adapter.on_tick = publish
    adapter.on_model = lambda model: out.put(("model", model))  # a task's scene was loaded
    try:
        while os.getppid() == server_pid:
            try:
                msg = intents.get(timeout=0.5)
            except queue.Empty:
                continue
            if isinstance(msg, _Start):
                adapter.start()
            elif isinstance(msg, _Stop):
                break
            elif isinstance(msg, SwapModel) and msg.classifier is None and msg.model_dir:
                # loaded beside the loop, so that intents behind it (an e-stop) are not held
                threading.Thread(
                    target=lambda m=msg: adapter.submit(_loaded(m)), name="smi-model-load"
                ).start()
            else:
                try:
                    adapter.submit(msg)
                except SmiError as exc:  # a task scene that does not build: said, loop goes on
                    adapter.loop.last_error = f"{type(msg).__name__}: {exc}"
    finally:
        adapter.stop()
        out.put(("stopped",))


def _loaded(msg: SwapModel) -> SwapModel:
    """The model loaded here, beside the loop (the loop's own load would stall a tick); if
    it does not load, the original intent lets the loop report why."""
    from smi_console.classifier.stream import StreamingClassifier

    try:
        clf = StreamingClassifier.load(msg.model_dir)
    except Exception:
        return msg
    return SwapModel(classifier=clf, name=msg.name or Path(msg.model_dir).name)


class LoopStartError(SmiError):
    """The live loop's process did not start (it died, or took too long)."""


def _raise(kind: str, text: str) -> None:
    if kind == "SourceError":
        raise SourceError(text)
    if kind in ("ModelError", "UnknownNameError", "FileNotFoundError"):
        raise ModelError(text)
    raise SmiError(f"the live loop did not start ({kind}: {text})")


class ProcessLoop:
    """The live loop in a child process, as the console's :class:`~.live.LiveLoop`.

    Builds the loop at construction (errors raised here: a bad source, a model that does
    not load); :meth:`start` begins ticking.

    Args:
        spec: what to build.
        start_timeout_s: how long the child may take to build the loop.
    """

    simulation = True

    def __init__(self, spec: LoopSpec, *, start_timeout_s: float = START_TIMEOUT_S) -> None:
        ctx = mp.get_context("spawn")
        self._intents: mp.Queue = ctx.Queue()
        self._out: mp.Queue = ctx.Queue()
        self._proc = ctx.Process(
            target=_child,
            args=(spec, self._intents, self._out, os.getpid()),
            name="smi-live-loop",
            daemon=True,
        )
        self._proc.start()
        msg = self._first_message(start_timeout_s)
        if msg[0] == "failed":
            self._proc.join(STOP_TIMEOUT_S)
            _raise(msg[1], msg[2])
        _, self.model, self._snap = msg  # type: tuple[str, mujoco.MjModel, Snapshot]
        self._history = FrameRing(spec.history)
        self._error: str | None = None
        self._ended: str | None = None
        self._stopping = False
        self.lost_s = 0.0
        self.resets = 0
        self.stages: dict[str, dict[str, float]] = {}
        self.on_model: Callable[[mujoco.MjModel], None] | None = None  # a task's new scene
        self._receiver = Worker("smi-loop-receiver", self._receive)
        self._receiver.start()

    def _first_message(self, timeout_s: float) -> tuple:
        """The child's ready (or failed) message; a child that dies first is said at once."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                return self._out.get(timeout=0.5)
            except queue.Empty:
                pass
            if not self._proc.is_alive():
                raise LoopStartError(
                    f"the live loop's process ended while starting (exit code "
                    f"{self._proc.exitcode}); see the log above"
                )
            if time.monotonic() > deadline:
                self._proc.kill()
                self._proc.join(STOP_TIMEOUT_S)
                raise LoopStartError(
                    f"the live loop's process did not start within {timeout_s:.0f} s"
                )

    @property
    def pid(self) -> int | None:
        """The child's process id."""
        return self._proc.pid

    @property
    def error(self) -> str | None:
        """The loop's last error (as the adapter says it), or why its process ended."""
        return self._ended or self._error

    def _receive(self, stop: threading.Event) -> None:
        while not stop.is_set():
            try:
                msg = self._out.get(timeout=0.2)
            except queue.Empty:
                if not self._proc.is_alive() and not self._stopping and self._ended is None:
                    self._ended = (
                        f"the live loop's process ended (exit code {self._proc.exitcode}); "
                        "restart smi-console serve"
                    )
                    log.error(self._ended)
                continue
            except (EOFError, OSError):
                return
            except Exception as exc:  # a message that does not unpickle: say it, stop reading
                self._ended = f"the live loop's messages cannot be read ({exc}); restart serve"
                log.exception("the live loop's receiver failed")
                return
            if msg[0] == "model":  # the child rebuilt its scene for another task
                self.model = msg[1]
                if self.on_model is not None:
                    self.on_model(self.model)
                continue
            if msg[0] != "tick":
                continue
            _, snap, self._error, self.lost_s, self.resets, stages = msg
            if snap.frame_ok:
                self._history.push(snap.frames, snap.frame_valid)
            if stages is not None:
                self.stages = stages
            self._snap = snap

    def start(self) -> None:
        """Begin ticking in real time (in the child)."""
        self._intents.put(_Start())

    def stop(self) -> None:
        """Stop the child (it releases its source) and wait for it."""
        self._stopping = True
        if self._proc.is_alive():
            self._intents.put(_Stop())
            self._proc.join(STOP_TIMEOUT_S)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(STOP_TIMEOUT_S)
        self._receiver.stop()

    def submit(self, command: Command) -> None:
        """Queue an intent for the child's loop (a loaded classifier travels as its folder)."""
        if isinstance(command, SwapModel) and command.classifier is not None:
            command = SwapModel(model_dir=command.model_dir, name=command.name)
        self._intents.put(command)

    def snapshot(self) -> Snapshot:
        """The latest snapshot the child sent."""
        return self._snap

    def history(self, n: int) -> np.ndarray:
        """The last ``n`` skin frames."""
        return self._history.last(n)

    def history_with_validity(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n`` skin frames and which patch delivered in each."""
        return self._history.last_with_validity(n)
