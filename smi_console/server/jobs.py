"""Retraining as a background job in its own process, with progress, cancel and results.

The job runs ``target(data_dir, out_dir, options, report, cancelled)`` in a spawned
process at lower priority and with few torch threads, so the live loop keeps real time.
``report(dict)`` sends progress (``epoch``, ``epochs``, ``loss``, ``val_acc``) through a
queue; ``cancelled()`` tells the trainer to stop; the target returns the validation
metrics and writes the model into ``out_dir``. On success the folder is registered as a
new version (not activated: the user compares and chooses).
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import queue
import shutil
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

from smi_console.errors import SmiError, TrainingError
from smi_console.server.procinfo import process_cpu_s
from smi_console.server.registry import ModelRegistry

JobState = Literal["idle", "running", "done", "failed", "cancelled"]
Priority = Literal["idle", "nice"]
DEFAULT_TARGET = "smi_console.server.train_worker:train"


STARVED_S = 15.0  # window over which a running retrain's CPU share is judged
STARVED_SHARE = 0.05  # below this share of one core over the window, it is waiting


class JobBusyError(SmiError, RuntimeError):
    """A retrain is already running (one at a time)."""


class CpuShare:
    """Whether a process is waiting for CPU: its share of one core over the last
    ``window_s`` seconds, from samples of its CPU time.

    Args:
        window_s: how far back the share is measured.
        min_share: below this share (over a full window) the process is waiting.
    """

    def __init__(self, window_s: float = STARVED_S, min_share: float = STARVED_SHARE) -> None:
        self.window_s, self.min_share = window_s, min_share
        self._samples: list[tuple[float, float]] = []

    def add(self, wall_s: float, cpu_s: float) -> float | None:
        """Add a sample; returns the share over the window once one is full, else ``None``."""
        self._samples.append((wall_s, cpu_s))
        while len(self._samples) > 2 and wall_s - self._samples[1][0] >= self.window_s:
            self._samples.pop(0)
        t0, c0 = self._samples[0]
        if wall_s - t0 < self.window_s:
            return None
        return (cpu_s - c0) / (wall_s - t0)

    def waiting(self, share: float | None) -> str | None:
        """The page's line for a share below ``min_share`` (``None`` otherwise)."""
        if share is None or share >= self.min_share:
            return None
        return (
            f"waiting for CPU: the training process had {100 * share:.0f} % of a core over "
            f"the last {self.window_s:.0f} s (the machine is busy, and a retrain at idle "
            "priority only gets the CPU time nothing else wants)"
        )


def _resolve(target: str) -> Callable[..., dict[str, Any]]:
    mod, _, fn = target.partition(":")
    return getattr(importlib.import_module(mod), fn)


def _entry(
    target: str, args: tuple, q: Any, cancel: Any, limits: tuple[int, int, str, int]
) -> None:
    """Child-process entry: lower priority, bounded threads, run the trainer, report.

    The trainer stops at its next batch once the server (pid ``limits[3]``, given by the
    server itself: a server killed while this process still starts up must count as gone
    too) has gone, whatever killed it, and the unfinished model folder is removed.
    """
    threads, nice, priority, parent = limits

    def orphaned() -> bool:  # the server died (however: kill -9 too): we were re-parented
        return os.getppid() != parent

    if orphaned():
        shutil.rmtree(args[1], ignore_errors=True)
        return
    try:  # at least ``nice``, whatever niceness the spawning thread had (the console's -5)
        os.setpriority(os.PRIO_PROCESS, 0, max(os.getpriority(os.PRIO_PROCESS, 0), nice))
        if priority == "idle" and hasattr(os, "SCHED_IDLE"):  # only CPU time nobody wants
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except OSError:
        pass
    os.environ["OMP_NUM_THREADS"] = str(threads)
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass

    def cancelled() -> bool:
        return cancel.is_set() or orphaned()

    try:
        fn = _resolve(target)
        metrics = fn(*args, report=lambda d: q.put(("progress", dict(d))), cancelled=cancelled)
        if orphaned():  # nobody will register it: leave no model folder behind
            shutil.rmtree(args[1], ignore_errors=True)
            return
        if cancel.is_set():
            q.put(("cancelled", None))
        else:
            q.put(("done", metrics))
    except BaseException as exc:
        if cancel.is_set():
            q.put(("cancelled", None))
        else:
            q.put(("failed", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"))


class TrainingJobs:
    """One retrain at a time, in a separate process.

    Args:
        registry: where finished models are registered.
        target: ``"module:function"`` of the trainer (see module docstring).
        threads: torch threads of the training process.
        nice: niceness of the training process (at least; absolute, not an increment).
        priority: ``idle``: also ``SCHED_IDLE`` (Linux), so training only gets CPU time
            that the live loop, the server and everything else leave (it can starve on a
            busy machine); ``nice``: niceness only.
        on_change: called (from the monitor thread) whenever the status changes.
        starved_s: the window over which the process's CPU share is judged: below
            ``STARVED_SHARE`` of a core over it, the status says it is ``waiting``.
    """

    def __init__(
        self,
        registry: ModelRegistry,
        *,
        target: str = DEFAULT_TARGET,
        threads: int = 1,
        nice: int = 10,
        priority: Priority = "idle",
        on_change: Callable[[], None] | None = None,
        starved_s: float = STARVED_S,
    ) -> None:
        self.registry = registry
        self.starved_s = starved_s
        self.target = target
        self.threads = threads
        self.nice = nice
        self.priority = priority
        self.on_change = on_change or (lambda: None)
        self._ctx = mp.get_context("spawn")
        self._lock = threading.Lock()
        self._proc: Any = None
        self._cancel: Any = None
        self._monitor: threading.Thread | None = None
        self._status: dict[str, Any] = {"state": "idle", "history": []}

    def status(self) -> dict[str, Any]:
        """A copy of the job status (state, progress, history, result)."""
        with self._lock:
            s = dict(self._status)
            s["history"] = list(s.get("history", []))
            return s

    def summary(self) -> dict[str, Any]:
        """What the live stream carries: state, version, epoch, the latest epoch's numbers.

        No history, options or metrics (the page fetches ``/api/train`` for those when
        the job revision changes), so its cost does not grow with the epochs run.
        """
        with self._lock:
            s = self._status
            out = {k: s.get(k) for k in ("state", "version", "epoch", "epochs", "waiting")}
            history = s.get("history") or []
            out["last"] = dict(history[-1]) if history else None
            if s.get("error"):
                out["error"] = str(s["error"]).split("\n")[0]
            return out

    @property
    def pid(self) -> int | None:
        """The process id of the latest job's training process (``None`` before one)."""
        return None if self._proc is None else self._proc.pid

    def running(self) -> bool:
        """Whether a job is running now."""
        return self.status()["state"] == "running"

    def start(
        self, data_dir: str | Path, options: dict[str, Any], *, data_hash: str = ""
    ) -> dict[str, Any]:
        """Start a retrain on the store in ``data_dir``; raises :class:`JobBusyError` if one runs."""
        with self._lock:
            if self._status["state"] == "running":
                raise JobBusyError("a retrain is already running; cancel it or wait for it to end")
            version, out_dir = self.registry.new_folder()
            q = self._ctx.Queue()
            self._cancel = self._ctx.Event()
            args = (str(data_dir), str(out_dir), dict(options))
            self._proc = self._ctx.Process(
                target=_entry,
                args=(
                    self.target,
                    args,
                    q,
                    self._cancel,
                    (self.threads, self.nice, self.priority, os.getpid()),
                ),
                name="smi-retrain",
                daemon=True,
            )
            act = self.registry.active()
            self._status = {
                "state": "running",
                "version": version,
                "started": time.time(),
                "options": dict(options),
                "data_hash": data_hash,
                "epoch": 0,
                "epochs": int(options.get("epochs", 0)),
                "history": [],
                "current": None
                if act is None
                else {"version": act.version, "metrics": act.metrics},
            }
            self._proc.start()
            self._monitor = threading.Thread(
                target=self._watch,
                args=(q, version, out_dir, data_hash),
                name="smi-retrain-monitor",
                daemon=True,
            )
            self._monitor.start()
        self.on_change()
        return self.status()

    def cancel(self) -> dict[str, Any]:
        """Ask the running job to stop (it is killed if it does not within 10 s)."""
        with self._lock:
            if self._status["state"] != "running":
                raise TrainingError(f"no retrain is running (state: {self._status['state']})")
            self._cancel.set()
        return self.status()

    def close(self) -> None:
        """Cancel a running job and wait for its process and monitor to end."""
        if self._cancel is not None:
            self._cancel.set()
        if self._proc is not None:
            self._proc.join(timeout=10.0)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join(timeout=5.0)
        if self._monitor is not None:
            self._monitor.join(timeout=5.0)

    def _set(self, **kv: Any) -> None:
        with self._lock:
            self._status.update(kv)
        self.on_change()

    def _check_cpu(self, share: CpuShare) -> None:
        """Say when the running retrain is starved of CPU (and when it is not any more)."""
        cpu = None if self.pid is None else process_cpu_s(self.pid)
        if cpu is None:
            return
        waiting = share.waiting(share.add(time.monotonic(), cpu))
        with self._lock:
            changed = self._status.get("waiting") != waiting
            if changed:
                self._status["waiting"] = waiting
        if changed:
            self.on_change()

    def _watch(self, q: Any, version: str, out_dir: Path, data_hash: str) -> None:
        cancel_at: float | None = None
        share = CpuShare(self.starved_s)
        while True:
            try:
                kind, payload = q.get(timeout=0.2)
            except queue.Empty:
                self._check_cpu(share)
                if self._cancel.is_set() and cancel_at is None:
                    cancel_at = time.monotonic()
                if (
                    cancel_at is not None
                    and time.monotonic() - cancel_at > 10.0
                    and self._proc.is_alive()
                ):
                    self._proc.kill()
                if not self._proc.is_alive() and q.empty():
                    self._finish(
                        "failed" if not self._cancel.is_set() else "cancelled",
                        version,
                        out_dir,
                        error=f"training process ended with code {self._proc.exitcode}",
                    )
                    return
                continue
            if kind == "progress":
                with self._lock:
                    self._status["history"].append(payload)
                    self._status["epoch"] = payload.get("epoch", self._status["epoch"])
                    if payload.get("epochs"):
                        self._status["epochs"] = payload["epochs"]
                self.on_change()
                continue
            if kind == "done":
                payload = dict(payload or {})
                baseline = payload.pop("baseline", None)
                if baseline is not None:
                    self._rebase(baseline)
                try:
                    entry = self.registry.add(
                        out_dir,
                        version=version,
                        data_hash=data_hash,
                        metrics=payload,
                        note="retrain",
                    )
                    self._finish("done", version, out_dir, metrics=entry.metrics)
                except Exception as exc:
                    self._finish("failed", version, out_dir, error=str(exc))
            else:
                self._finish(kind, version, out_dir, error=payload if kind == "failed" else None)
            self._proc.join(timeout=10.0)
            return

    def _rebase(self, baseline: dict[str, Any]) -> None:
        """The comparison's baseline becomes the active model measured on the new model's
        validation trajectories (its stored metrics are from its own split, another set of
        trajectories once the store has grown)."""
        with self._lock:
            cur = self._status.get("current")
            if cur is not None:
                self._status["current"] = {**cur, "metrics": baseline, "same_split": True}

    def _finish(self, state: JobState, version: str, out_dir: Path, **kv: Any) -> None:
        if state != "done":
            shutil.rmtree(out_dir, ignore_errors=True)
        self._set(state=state, finished=time.time(), waiting=None, **kv)
