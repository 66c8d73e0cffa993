"""Recording 375-step trajectories from the live loop into the store."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from smi_console.data.meta import TrajectoryMeta
from smi_console.errors import SmiError
from smi_console.server.state import ConsoleState
from smi_console.skin.frame import RATE_HZ, TRAJECTORY_STEPS, side_index


class RecordingBusyError(SmiError, RuntimeError):
    """A recording is already running (one at a time)."""


class RecordingInterrupted(SmiError, RuntimeError):
    """The live loop was reset during a recording (the partial trajectory is dropped)."""


def _operator(state: ConsoleState, name: str) -> str:
    """The name a recording stores: an injection's "default" is the console's operator."""
    return state.operator if name == "default" else name


def save_frames(
    state: ConsoleState,
    frames: np.ndarray,
    *,
    label: str,
    sides: tuple[str, ...],
    tags: tuple[str, ...] = (),
    params: dict[str, Any] | None = None,
) -> list[int]:
    """Store ``frames (T, 2, 301)`` as one trajectory per side; returns the new ids."""
    ids = []
    inj = state.last_inject
    for side in sides:
        meta = TrajectoryMeta(
            label=label,
            side=side,  # type: ignore[arg-type]
            operator=_operator(state, inj.operator if inj is not None else "default"),
            source="recorded",
            tags=tags,
            params=dict(params or {}),
        )
        ids.append(state.dataset.add(np.ascontiguousarray(frames[:, side_index(side)]), meta))
    state.revs.store += 1
    return ids


def start_recording(
    state: ConsoleState, *, label: str, sides: tuple[str, ...], steps: int = TRAJECTORY_STEPS
) -> dict[str, Any]:
    """Record the next ``steps`` frames in a thread and store them; raises if one is running."""
    with state.lock:
        if state.recording is not None and not state.recording.get("finished"):
            raise RecordingBusyError("a recording is already running; wait for it to finish")
        start = state.loop.snapshot().seq
        rec = {"label": label, "sides": list(sides), "steps": steps, "done": 0, "finished": False}
        state.recording = rec
    inj = state.last_inject
    params = {"injected": inj.motion, "force": inj.force} if inj is not None else {}

    def _run() -> None:
        deadline = time.monotonic() + steps / RATE_HZ * 4 + 5.0
        last = start
        try:
            while True:
                seq = state.loop.snapshot().seq
                if seq < last:  # the loop restarts its tick count when the scene is reset
                    raise RecordingInterrupted(
                        f"the scene was reset {max(0, last - start) / RATE_HZ:.1f} s into the "
                        "recording, so nothing was saved (a trajectory must not span a "
                        "reset); record again"
                    )
                last = seq
                rec["done"] = min(steps, seq - start)
                if seq - start >= steps:
                    break
                if time.monotonic() > deadline:
                    raise TimeoutError("the live loop stopped ticking during the recording")
                time.sleep(0.05)
            frames = state.loop.history(seq - start)[:steps]
            if len(frames) < steps:
                raise RuntimeError(f"only {len(frames)} of {steps} frames were kept")
            rec["ids"] = save_frames(state, frames, label=label, sides=sides, params=params)
        except Exception as exc:  # reported on the page, never kills the server
            rec["error"] = str(exc)
        rec["finished"] = True
        state.revs.store += 1

    threading.Thread(target=_run, name="smi-recorder", daemon=True).start()
    return dict(rec)
