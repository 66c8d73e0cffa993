"""Write a plain MCAP file that Foxglove opens and plots without any setup.

Unlike a rosbag2 bag (:mod:`smi_console.data.bag_write`), nothing here needs a message
package: every channel is JSON with a JSON schema, or one of Foxglove's well-known
schemas, written with ``foxglove-sdk``. The timeline is the bag's (trajectories one after
another at 100 Hz, :func:`smi_console.data.bag_layout.place`). Channels:

- ``/smi/skin/left``, ``/smi/skin/right`` (``smi.SkinFrame``): ``timestamp``, ``seq``,
  ``valid`` and one array of the 43 cells per channel, ``f1 f2 f3 p ax ay az``; plot e.g.
  ``/smi/skin/left.f1[7]``. Values are written with 5 decimals (float32 holds ~7): this
  file is for looking at; the rosbag2 export is the loss-free one.
- ``/smi/label`` (``foxglove.Log``): a line at the start and end of every trajectory.
- ``/smi/label/active`` (``smi.ActiveLabel``): the class on each patch (``""`` between
  trajectories) at every change, for a State Transitions panel.
- ``/smi/probabilities/<side>`` (``smi.ClassProbabilities``): one number per class, keyed
  by the class slug with ``_`` for ``-`` (``torque_left``), and ``top``, the likeliest.
- ``/smi/command/<side>`` (``smi.ArmCommand``): ``vx vy vz wx wy wz gripper wheel``.

A store has no probabilities or commands: pass them as ``loop`` ticks. A later change
replays stored frames through the live loop and passes what it computes per tick here;
without ``loop`` those channels are left out.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from functools import cache
from pathlib import Path
from typing import Any, NamedTuple

import foxglove
import numpy as np
from foxglove.channels import LogChannel
from foxglove.messages import Log, LogLevel, Timestamp
from tqdm.auto import tqdm

from smi_console.classes import CLASS_SLUGS, class_index
from smi_console.data.bag_layout import LABEL_TOPIC, SKIN_TOPICS, Placed, TrajectoryLike, place
from smi_console.data.bag_write import staged
from smi_console.data.store import Store
from smi_console.errors import InvalidFrameError, ShapeError
from smi_console.skin.frame import CHANNELS, N_CELLS, N_CHANNELS, SIDES, Side

ACTIVE_LABEL_TOPIC = "/smi/label/active"
PROBABILITY_TOPICS: dict[Side, str] = {side: f"/smi/probabilities/{side}" for side in SIDES}
COMMAND_TOPICS: dict[Side, str] = {side: f"/smi/command/{side}" for side in SIDES}
COMMAND_FIELDS = ("vx", "vy", "vz", "wx", "wy", "wz", "gripper", "wheel")
DECIMALS = 5  # of the skin values in the JSON
_SCALE = 10**DECIMALS


class LoopTick(NamedTuple):
    """What the live loop computes at one tick (rows: left, right)."""

    stamp_ns: int
    probabilities: np.ndarray  # (2, C), classes in the order of ``classes``
    commands: np.ndarray  # (2, 8): vx vy vz wx wy wz gripper wheel, per arm


class FoxgloveSummary(NamedTuple):
    """What :func:`write_mcap_foxglove` wrote."""

    path: Path
    n_trajectories: int
    n_frames: int
    n_loop_ticks: int
    n_bytes: int


def write_mcap_foxglove(
    source: Store | Iterable[TrajectoryLike],
    out: str | os.PathLike[str],
    *,
    loop: Iterable[LoopTick] = (),
    classes: Sequence[str] = CLASS_SLUGS,
    start_ns: int | None = None,
    total: int | None = None,
    progress: bool = False,
) -> FoxgloveSummary:
    """Write trajectories (and what the live loop made of them) to the new MCAP file ``out``.

    Args:
        source: a store (every non-deleted trajectory, in id order) or trajectories
            (``Store.iter_trajectories`` items or ``(signals, meta)`` pairs), in order.
        out: the ``.mcap`` file to create; never overwritten.
        loop: per-tick class probabilities and commands on the same timeline (stamps as
            :func:`~smi_console.data.bag_layout.place` gives them), in any order.
        classes: the class order of ``LoopTick.probabilities``.
        start_ns: stamp of the first frame; default the first trajectory's creation time.
        total: number of trajectories, for the progress bar (known for a store).
        progress: show a tqdm bar.

    Raises:
        StateConflictError: ``out`` exists.
        ShapeError: a loop tick whose arrays are not ``(2, len(classes))`` and ``(2, 8)``.
        InvalidFrameError: a loop tick with NaN or inf, or signals not in [0, 1].
    """
    classes = tuple(classes)
    for c in classes:
        class_index(c)
    if isinstance(source, Store):
        total, source = len(source), source.iter_trajectories()
    ctx = foxglove.Context()
    n_traj = n_frames = n_ticks = 0
    with staged(out) as tmp:
        with foxglove.open_mcap(tmp, context=ctx):
            skin = {
                s: foxglove.Channel(t, schema=_skin_schema(), context=ctx)
                for s, t in SKIN_TOPICS.items()
            }
            log = LogChannel(LABEL_TOPIC, context=ctx)
            active = foxglove.Channel(ACTIVE_LABEL_TOPIC, schema=_active_schema(), context=ctx)
            for p in tqdm(place(source, start_ns), total=total, disable=not progress, unit="traj"):
                _write_trajectory(p, skin[p.meta.side], log, active)
                n_traj, n_frames = n_traj + 1, n_frames + len(p.signals)
            loop_channels: tuple[dict[Side, Any], dict[Side, Any]] | None = None
            for tick in loop:
                if loop_channels is None:
                    loop_channels = _loop_channels(ctx, classes)
                _write_tick(tick, classes, *loop_channels)
                n_ticks += 1
    out = Path(out)
    return FoxgloveSummary(out, n_traj, n_frames, n_ticks, out.stat().st_size)


def _write_trajectory(p: Placed, skin: Any, log: Any, active: Any) -> None:
    side, meta, stamps = p.meta.side, p.meta, p.stamps_ns.tolist()
    what = f"{meta.label} on the {side} patch ({len(stamps)} steps"
    what += f", trajectory {p.tid})" if p.tid is not None else ")"
    detail = f"operator {meta.operator}, support {meta.support}, source {meta.source}"
    _log(log, stamps[0], f"start {what}: {detail}")
    active.log(_active(stamps[0], side, meta.label), log_time=stamps[0])
    q = np.rint(p.signals.reshape(-1, N_CELLS, N_CHANNELS).transpose(0, 2, 1) * _SCALE)
    table = _number_table()
    for k, (ns, cells) in enumerate(zip(stamps, q.astype(np.int64), strict=True)):
        arrays = ",".join(
            f'"{ch}":[{",".join(row)}]' for ch, row in zip(CHANNELS, table[cells], strict=True)
        )
        head = f'{{"timestamp":{_stamp_json(ns)},"seq":{p.first_tick + k},"valid":true,'
        skin.log(f"{head}{arrays}}}".encode(), log_time=ns)
    _log(log, stamps[-1], f"end {what}")
    after = stamps[-1] + 1  # the label ends with its last frame
    active.log(_active(after, side, ""), log_time=after)


def _write_tick(
    tick: LoopTick,
    classes: tuple[str, ...],
    probs: dict[Side, Any],
    commands: dict[Side, Any],
) -> None:
    p = np.asarray(tick.probabilities, np.float64)
    c = np.asarray(tick.commands, np.float64)
    if p.shape != (len(SIDES), len(classes)) or c.shape != (len(SIDES), len(COMMAND_FIELDS)):
        raise ShapeError(
            f"loop tick at {tick.stamp_ns} ns: probabilities {p.shape} and commands {c.shape}, "
            f"expected ({len(SIDES)}, {len(classes)}) and ({len(SIDES)}, {len(COMMAND_FIELDS)})"
        )
    if not (np.isfinite(p).all() and np.isfinite(c).all()):
        raise InvalidFrameError(f"loop tick at {tick.stamp_ns} ns: NaN or inf (JSON has none)")
    ns = int(tick.stamp_ns)
    stamp = _stamp(ns)
    for i, side in enumerate(SIDES):
        row = dict(zip((_key(k) for k in classes), p[i].tolist(), strict=True))
        top = classes[int(np.argmax(p[i]))]
        probs[side].log(json.dumps({"timestamp": stamp, **row, "top": top}).encode(), log_time=ns)
        cmd = dict(zip(COMMAND_FIELDS, c[i].tolist(), strict=True))
        commands[side].log(json.dumps({"timestamp": stamp, **cmd}).encode(), log_time=ns)


def _loop_channels(
    ctx: foxglove.Context, classes: tuple[str, ...]
) -> tuple[dict[Side, Any], dict[Side, Any]]:
    number = {"type": "number"}
    prob_schema = _object(
        "smi.ClassProbabilities",
        {**{_key(c): number for c in classes}, "top": {"type": "string", "enum": list(classes)}},
    )
    cmd_schema = _object("smi.ArmCommand", dict.fromkeys(COMMAND_FIELDS, number))
    return (
        {
            s: foxglove.Channel(t, schema=prob_schema, context=ctx)
            for s, t in PROBABILITY_TOPICS.items()
        },
        {s: foxglove.Channel(t, schema=cmd_schema, context=ctx) for s, t in COMMAND_TOPICS.items()},
    )


def _log(channel: Any, ns: int, text: str) -> None:
    stamp = Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)
    msg = Log(timestamp=stamp, level=LogLevel.Info, message=text, name="smi.label")
    channel.log(msg, log_time=ns)


def _active(ns: int, side: Side, label: str) -> bytes:
    return json.dumps({"timestamp": _stamp(ns), "patch": side, "label": label}).encode()


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _stamp_json(ns: int) -> str:
    return f'{{"sec":{ns // 1_000_000_000},"nsec":{ns % 1_000_000_000}}}'


def _key(slug: str) -> str:
    """A class slug as a field name Foxglove's message paths take (no ``-``)."""
    return slug.replace("-", "_")


@cache
def _number_table() -> np.ndarray:
    """``table[k]`` is the JSON text of ``k / 10**DECIMALS`` (formatting floats is slow)."""
    texts = [f"{k / _SCALE:.{DECIMALS}f}".rstrip("0").rstrip(".") for k in range(_SCALE + 1)]
    return np.asarray(texts, dtype=object)


def _object(title: str, properties: dict[str, Any]) -> dict[str, Any]:
    """A JSON schema of an object with a Foxglove ``timestamp`` and ``properties``."""
    integer = {"type": "integer"}
    stamp = {"type": "object", "properties": {"sec": integer, "nsec": integer}}
    return {"type": "object", "title": title, "properties": {"timestamp": stamp, **properties}}


def _skin_schema() -> dict[str, Any]:
    cells = {
        "type": "array",
        "items": {"type": "number", "minimum": 0, "maximum": 1},
        "minItems": N_CELLS,
        "maxItems": N_CELLS,
    }
    return _object(
        "smi.SkinFrame",
        {
            "seq": {"type": "integer"},
            "valid": {"type": "boolean"},
            **dict.fromkeys(CHANNELS, cells),
        },
    )


def _active_schema() -> dict[str, Any]:
    string = {"type": "string"}
    return _object("smi.ActiveLabel", {"patch": string, "label": string})
