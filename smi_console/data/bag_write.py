"""Write stored trajectories to a ROS 2 bag (sqlite3 or MCAP storage), without ROS.

Each trajectory becomes a span of ``SkinFrame`` messages on its patch's topic at 100 Hz,
the trajectories one after another on one timeline, with a ``SkinLabel`` START and END
around each span (layout: :mod:`smi_console.data.bag_layout`, docs/ros.md). Frames are
streamed one trajectory at a time, so memory stays bounded; the bag is written into a
temporary folder beside ``out`` and renamed at the end, so ``out`` is either a complete
bag or absent.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import NamedTuple

from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from tqdm.auto import tqdm

from smi_console.data.bag_labels import meta_to_json
from smi_console.data.bag_layout import (
    BAG_STORAGES,
    END,
    FRAME_IDS,
    LABEL_TOPIC,
    SKIN_FRAME_TYPE,
    SKIN_LABEL_TYPE,
    SKIN_TOPICS,
    START,
    BagStorage,
    Placed,
    TrajectoryLike,
    place,
    skin_typestore,
)
from smi_console.data.schema import fsync
from smi_console.data.store import Store
from smi_console.errors import StateConflictError, StoreError, check_choice

BAG_VERSION = 8  # rosbag2 metadata version: Iron and Jazzy read it (Humble: see docs/ros.md)
_PLUGINS = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}


class BagSummary(NamedTuple):
    """What :func:`write_bag` wrote."""

    path: Path
    storage: BagStorage
    n_trajectories: int
    n_frames: int
    n_bytes: int  # all files of the bag


def write_bag(
    source: Store | Iterable[TrajectoryLike],
    out: str | os.PathLike[str],
    *,
    storage: BagStorage = "sqlite3",
    start_ns: int | None = None,
    total: int | None = None,
    progress: bool = False,
) -> BagSummary:
    """Write trajectories to the new rosbag2 folder ``out``.

    Args:
        source: a store (every non-deleted trajectory, in id order) or trajectories
            (``Store.iter_trajectories`` items or ``(signals, meta)`` pairs), in bag order.
        out: the bag folder to create; it must not exist (never overwritten).
        storage: ``sqlite3`` (a ``.db3``, the ROS 2 default up to Humble) or ``mcap``
            (a ``.mcap``, the default since Iron; Foxglove opens it as it is).
        start_ns: stamp of the first frame; default the first trajectory's creation time.
        total: number of trajectories, for the progress bar (known for a store).
        progress: show a tqdm bar.

    Raises:
        StateConflictError: ``out`` exists.
        StoreError: the folder ``out`` would go in does not exist.
        ShapeError, InvalidFrameError: a trajectory's signals are not ``(T, 301)`` in [0, 1].
    """
    check_choice("bag storage", storage, BAG_STORAGES)
    if isinstance(source, Store):
        total, source = len(source), source.iter_trajectories()
    typestore = skin_typestore()
    frame_cls, label_cls = typestore.types[SKIN_FRAME_TYPE], typestore.types[SKIN_LABEL_TYPE]
    header_cls, time_cls = (
        typestore.types["std_msgs/msg/Header"],
        typestore.types["builtin_interfaces/msg/Time"],
    )

    def stamp(ns: int) -> object:
        return time_cls(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def label(p: Placed, event: int, ns: int) -> bytes:
        msg = label_cls(
            header=header_cls(stamp=stamp(ns), frame_id=FRAME_IDS[p.meta.side]),
            event=event,
            patch=p.meta.side,
            label=p.meta.label,
            steps=len(p.signals),
            signal_sha256=p.sha256,
            meta_json=meta_to_json(p.meta, p.tid),
        )
        return typestore.serialize_cdr(msg, SKIN_LABEL_TYPE)

    n_traj = n_frames = 0
    with (
        staged(out) as tmp,
        Writer(tmp, version=BAG_VERSION, storage_plugin=_PLUGINS[storage]) as w,
    ):
        w.set_custom_data("smi_console.format", "smi-skin-bag/1")
        skin = {
            side: w.add_connection(topic, SKIN_FRAME_TYPE, typestore=typestore)
            for side, topic in SKIN_TOPICS.items()
        }
        labels = w.add_connection(LABEL_TOPIC, SKIN_LABEL_TYPE, typestore=typestore)
        bar = tqdm(place(source, start_ns), total=total, disable=not progress, unit="traj")
        for p in bar:
            side, stamps = p.meta.side, p.stamps_ns.tolist()
            conn, frame_id = skin[side], FRAME_IDS[side]
            w.write(labels, stamps[0], label(p, START, stamps[0]))
            for k, (ns, values) in enumerate(zip(stamps, p.signals, strict=True)):
                msg = frame_cls(
                    header=header_cls(stamp=stamp(ns), frame_id=frame_id),
                    seq=p.first_tick + k,
                    patch=side,
                    valid=True,
                    values=values,
                )
                w.write(conn, ns, typestore.serialize_cdr(msg, SKIN_FRAME_TYPE))
            w.write(labels, stamps[-1], label(p, END, stamps[-1]))
            n_traj, n_frames = n_traj + 1, n_frames + len(stamps)
    out = Path(out)
    size = sum(f.stat().st_size for f in out.iterdir())
    return BagSummary(out, storage, n_traj, n_frames, size)


@contextlib.contextmanager
def staged(out: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a path to write ``out`` at, moved to ``out`` (file or folder) on success.

    The path lies in a hidden folder beside ``out`` and has ``out``'s name (rosbag2
    names its storage file after the bag folder); everything is fsynced before the
    rename, and the hidden folder is removed either way.

    Raises:
        StateConflictError: ``out`` exists (checked before and after writing).
        StoreError: ``out``'s folder does not exist.
    """
    out = Path(out)
    if not out.parent.is_dir():
        raise StoreError(f"the folder {out.parent} does not exist: create it first")
    if out.exists():
        raise StateConflictError(f"{out} exists: choose a new name (exports never overwrite)")
    stage = out.parent / f".{out.name}.{os.getpid()}.tmp"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir()
    try:
        tmp = stage / out.name
        try:
            yield tmp
        except WriterError as exc:
            raise StoreError(f"writing {out} failed: {exc}") from None
        for f in [tmp, *(tmp.iterdir() if tmp.is_dir() else ())]:
            fsync(f)
        if out.exists():
            raise StateConflictError(f"{out} appeared while it was written: not overwritten")
        os.rename(tmp, out)
        fsync(out.parent)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
