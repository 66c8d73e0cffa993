"""Cut the labelled trajectories of a ROS 2 bag into a store (created, or appended to).

Each START/END pair on the label topic (:mod:`smi_console.data.bag_layout`) becomes one
trajectory: the frames of its patch from the START's stamp to the END's. Labels that carry
their metadata (bags :func:`~smi_console.data.bag_write.write_bag` wrote) give back the
original trajectory exactly, ids too when the store is new; bare labels give source
``imported``. The import is one transaction: a damaged span changes nothing.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np
from tqdm.auto import tqdm

from smi_console.data.bag_labels import LabelSpan
from smi_console.data.bag_layout import LABEL_TOPIC, SKIN_TOPICS, PatchFrames
from smi_console.data.bag_read import BagReader
from smi_console.data.queries import insert, prepare
from smi_console.data.schema import db_path
from smi_console.data.store import Store
from smi_console.errors import CorruptFileError, InvalidFrameError, StoreError
from smi_console.skin.frame import Side

log = logging.getLogger(__name__)


class BagImport(NamedTuple):
    """What :func:`import_bag` did."""

    ids: list[int]  # the new trajectories' ids, in the order their spans end
    skipped: int  # spans whose signals and label the store already held
    created: bool  # the store was created by this import


def import_bag(
    bag: str | os.PathLike[str],
    store_dir: str | os.PathLike[str],
    *,
    label_topic: str = LABEL_TOPIC,
    skin_topics: Mapping[Side, str] = SKIN_TOPICS,
    mark_imported: bool = False,
    progress: bool = False,
) -> BagImport:
    """Add every labelled span of ``bag`` to the store in ``store_dir`` as a trajectory.

    A new store is created when ``store_dir`` holds none; its trajectory length is the
    spans' common length (any length if they differ or a label leaves it out). Ids from
    the labels are kept when
    the store was empty. Spans the store already holds (same signal hash and label) are
    skipped and logged, never added twice. The bag is only read.

    Args:
        bag: a rosbag2 folder, ``.db3`` or ``.mcap``.
        store_dir: the store to add to, or the folder to create it in.
        label_topic: the SkinLabel topic.
        skin_topics: the SkinFrame topic of each patch.
        mark_imported: set every source to ``imported`` instead of what the labels say.
        progress: show a tqdm bar.

    Raises:
        StoreError: no labelled span in the bag, or the store refuses a trajectory.
        CorruptFileError: a span whose frames disagree with its label (count, hash, gaps).
        InvalidFrameError: a span with frames the source flagged invalid.
        (and every error of :class:`~smi_console.data.bag_read.BagReader`)
    """
    store_dir = Path(store_dir)
    with BagReader(bag, skin_topics=skin_topics, label_topic=label_topic) as reader:
        spans = reader.spans()
        if not spans:
            raise StoreError(
                f"{reader.path} has no labelled span on {label_topic}: nothing to import"
            )
        created, existed = not db_path(store_dir).exists(), store_dir.exists()
        lengths = {s.steps for s in spans}
        steps = lengths.pop() if len(lengths) == 1 and 0 not in lengths else None
        # create refuses a folder with anything in it, so cleaning up removes only the store
        store = Store.create(store_dir, steps=steps) if created else Store.open(store_dir)
        try:
            with store:
                ids, skipped = _import(
                    reader, store, spans, mark_imported=mark_imported, progress=progress
                )
                return BagImport(ids, skipped, created)
        except BaseException:
            if created:
                _remove_store(store_dir, keep_folder=existed)
            raise


def _remove_store(store_dir: Path, *, keep_folder: bool) -> None:
    if not keep_folder:
        shutil.rmtree(store_dir, ignore_errors=True)
        return
    for p in store_dir.iterdir():
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def _import(
    reader: BagReader,
    store: Store,
    spans: tuple[LabelSpan, ...],
    *,
    mark_imported: bool,
    progress: bool,
) -> tuple[list[int], int]:
    tids = [s.tid for s in spans]
    with store._write("importing a bag") as conn:
        empty = conn.execute("SELECT COUNT(*) FROM trajectories").fetchone()[0] == 0
        keep_ids = empty and None not in tids and len(set(tids)) == len(tids)
        held = set(conn.execute("SELECT signal_sha256, label FROM trajectories").fetchall())
        new_ids, skipped = [], 0
        bar = tqdm(reader.labelled(), total=len(spans), disable=not progress, unit="traj")
        for i, (span, frames) in enumerate(bar):
            where = f"{reader.path}: the {span.label} span on {span.side} at {span.start_ns} ns"
            values = _check(span, frames, where)
            meta = dataclasses.replace(span.meta, source="imported") if mark_imported else span.meta
            row = prepare(i, values, meta, store.steps, store.codec)
            if span.signal_sha256 and row.sha256 != span.signal_sha256:
                raise CorruptFileError(f"{where}: the frames do not match the label's SHA-256")
            if (row.sha256, meta.label) in held:  # already here: never twice
                skipped += 1
                continue
            held.add((row.sha256, meta.label))
            new_ids.append(insert(conn, row, tid=span.tid if keep_ids else None))
    if skipped:
        log.warning(
            "import: %d of the %d labelled spans in %s are already in the store (same signals "
            "and label): skipped",
            skipped,
            len(spans),
            reader.path.name,
        )
    return new_ids, skipped


def _check(span: LabelSpan, frames: PatchFrames, where: str) -> np.ndarray:
    """The span's ``(T, 301)`` values, if its frames make a whole trajectory."""
    n = len(frames.values)
    if n == 0:
        raise CorruptFileError(f"{where}: no frames on its patch topic lie in the span")
    if span.steps and n != span.steps:
        raise CorruptFileError(f"{where}: {n} frames, the label says {span.steps}")
    if not frames.valid.all():
        raise InvalidFrameError(
            f"{where}: {int(np.count_nonzero(~frames.valid))} frames are flagged invalid; "
            "a stored trajectory holds valid frames only"
        )
    gaps = np.flatnonzero(np.diff(frames.seq) != 1)
    if gaps.size:
        k = int(gaps[0])
        raise CorruptFileError(
            f"{where}: seq jumps from {frames.seq[k]} to {frames.seq[k + 1]} (frames missing); "
            "a stored trajectory has no gaps"
        )
    return frames.values
