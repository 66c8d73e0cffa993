"""Export a whole store to one portable ``.npz`` file and import it back, loss-free.

The file is an ordinary NumPy ``.npz`` (a zip archive) that ``np.load`` opens without
pickle:

- ``signals.npy``: ``(sum of T, 301)`` float32, the trajectories one after the other;
- ``steps.npy``: ``(N,)`` int64, T of each trajectory (split ``signals`` with cumsum);
- ``labels.npy``: ``(N,)`` str, class slugs; ``ids.npy``: ``(N,)`` int64, ids in the store;
- ``metadata.json``: format name and version, store settings, one JSON object per
  trajectory (all of :class:`TrajectoryMeta`, the deleted flag and its SHA-256).

Export and import stream one trajectory at a time, so memory stays bounded. An import is
one transaction and every trajectory's SHA-256 is checked, so a truncated or corrupt
file changes nothing.
"""

from __future__ import annotations

import io
import json
import logging
import os
import shutil
import sqlite3
import time
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, NamedTuple

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.data.codec import DTYPE
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.queries import insert, prepare, read_signals, select_records
from smi_console.data.records import TrajectoryRecord
from smi_console.data.schema import fsync
from smi_console.data.store import Store
from smi_console.errors import CorruptFileError, SchemaVersionError, SmiError, StoreError
from smi_console.skin.frame import FRAME_WIDTH

FILE_FORMAT = "smi-console-dataset"
# Bump when the file layout changes; importers refuse newer versions. An optional new
# trajectory key is not a layout change: ``action_step`` came without a bump, since
# files without it import as None and older importers ignore keys they do not know.
log = logging.getLogger(__name__)
FILE_VERSION = 1
_READ_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError, ValueError)


class ExportSummary(NamedTuple):
    """What :func:`export_dataset` wrote."""

    path: Path
    n_trajectories: int
    n_bytes: int


def export_dataset(
    store: Store,
    out: str | os.PathLike[str],
    *,
    include_deleted: bool = True,
    compress: bool = False,
) -> ExportSummary:
    """Write every trajectory of ``store`` to the ``.npz`` file ``out`` (atomically).

    Args:
        store: the store to export (a consistent snapshot is read).
        out: destination file; written to a temporary name, fsynced, then renamed.
        include_deleted: also export soft-deleted trajectories (with their flag).
        compress: deflate ``signals.npy`` in the zip. Noisy float32 signals shrink only
            ~10 % this way (measured) at several times the export time, so it is off by default.
    """
    out = Path(out)
    if out.is_dir():
        raise StoreError(f"{out} is a folder: give the export a file name, e.g. {out / 'data.npz'}")
    if not out.parent.is_dir():
        raise StoreError(f"the folder {out.parent} does not exist: create it first")
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    clause = "" if include_deleted else "WHERE deleted = 0"
    try:
        with store._read("exporting") as conn:
            recs = select_records(conn, clause)
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
                _write_signals(zf, conn, recs, str(store.path), compress=compress)
                _write_npy(zf, "steps.npy", np.asarray([r.steps for r in recs], np.int64))
                _write_npy(zf, "labels.npy", np.asarray([r.label for r in recs], dtype=np.str_))
                _write_npy(zf, "ids.npy", np.asarray([r.id for r in recs], np.int64))
                zf.writestr("metadata.json", json.dumps(_metadata(store, recs), indent=1))
        fsync(tmp)
        os.replace(tmp, out)
        fsync(out.parent)
    finally:
        tmp.unlink(missing_ok=True)
    return ExportSummary(out, len(recs), out.stat().st_size)


def import_dataset(
    file: str | os.PathLike[str],
    store: Store,
    *,
    mark_imported: bool = False,
    include_deleted: bool = True,
) -> list[int]:
    """Add every trajectory of an exported file to ``store`` in one transaction.

    Ids are kept when ``store`` is empty, otherwise new ones are given (in file order).

    Args:
        file: an ``.npz`` written by :func:`export_dataset`.
        store: destination store (opened writable).
        mark_imported: set every trajectory's source to ``imported`` instead of keeping it.
        include_deleted: also import trajectories flagged deleted (flag kept).

    Returns:
        The new ids, in file order. Deleted ones left out, and trajectories the store
        already holds (the same signals and label), are skipped; the latter are logged.

    Raises:
        CorruptFileError: the file is truncated, damaged or not an exported dataset.
        SchemaVersionError: the file was written by a newer version.
    """
    file = Path(file)
    with _open_zip(file) as zf:
        entries = _read_metadata(zf, file)["trajectories"]
        records = [_record(e, file, i, mark_imported) for i, e in enumerate(entries)]
        _check_index_arrays(zf, file, entries)
        with store._write("importing") as conn:
            keep_ids = conn.execute("SELECT COUNT(*) FROM trajectories").fetchone()[0] == 0
            held = set(conn.execute("SELECT signal_sha256, label FROM trajectories").fetchall())
            new_ids, skipped = [], 0
            for i, (rec, raw) in enumerate(zip(records, _signals(zf, file, entries), strict=True)):
                if rec.deleted and not include_deleted:
                    continue
                row = prepare(i, raw, rec.meta, store.steps, store.codec)
                if row.sha256 != rec.signal_sha256:
                    raise CorruptFileError(
                        f"{file}: trajectory {rec.id} does not match its SHA-256"
                    )
                if (row.sha256, rec.label) in held:  # already here: never twice
                    skipped += 1
                    continue
                held.add((row.sha256, rec.label))
                tid = rec.id if keep_ids else None
                new_ids.append(insert(conn, row, tid=tid, deleted=rec.deleted))
    if skipped:
        log.warning(
            "import: %d of the %d trajectories in %s are already in the store (same signals "
            "and label): skipped",
            skipped,
            len(records),
            file.name,
        )
    return new_ids


def import_new_store(
    file: str | os.PathLike[str], directory: str | os.PathLike[str], *, mark_imported: bool = False
) -> list[int]:
    """Create a store in ``directory`` with the exported file's settings and import into it.

    On any error the directory is removed again if this call created it.
    """
    file, directory = Path(file), Path(directory)
    with _open_zip(file) as zf:
        settings = _read_metadata(zf, file)["store"]
    existed = directory.exists()
    try:
        with Store.create(directory, steps=settings["steps"], codec=settings["codec"]) as store:
            return import_dataset(file, store, mark_imported=mark_imported)
    except BaseException:
        if not existed:
            shutil.rmtree(directory, ignore_errors=True)
        raise


def _metadata(store: Store, recs: list[TrajectoryRecord]) -> dict[str, Any]:
    return {
        "format": FILE_FORMAT,
        "format_version": FILE_VERSION,
        "store_schema_version": store.schema_version,
        "exported": time.time(),
        "classes": list(CLASS_SLUGS),
        "frame_width": FRAME_WIDTH,
        "store": {"steps": store.steps, "codec": store.codec},
        "trajectories": [
            {
                "id": r.id,
                "label": r.meta.label,
                "side": r.meta.side,
                "support": r.meta.support,
                "operator": r.meta.operator,
                "source": r.meta.source,
                "seed": r.meta.seed,
                "onset_step": r.meta.onset_step,
                "action_step": r.meta.action_step,
                "prior_label": r.meta.prior_label,
                "tags": list(r.meta.tags),
                "params": r.meta.params,
                "created": r.meta.created,
                "deleted": r.deleted,
                "steps": r.steps,
                "signal_sha256": r.signal_sha256,
            }
            for r in recs
        ],
    }


def _write_signals(
    zf: zipfile.ZipFile,
    conn: sqlite3.Connection,
    recs: list[TrajectoryRecord],
    where: str,
    *,
    compress: bool,
) -> None:
    """Stream every trajectory into one ``(sum T, 301)`` ``signals.npy`` member."""
    info = zipfile.ZipInfo("signals.npy", time.localtime()[:6])
    info.compress_type = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    shape = (sum(r.steps for r in recs), FRAME_WIDTH)
    with zf.open(info, "w", force_zip64=True) as fp:
        np.lib.format.write_array_header_2_0(
            fp, {"descr": DTYPE.str, "fortran_order": False, "shape": shape}
        )
        for r in recs:
            fp.write(read_signals(conn, r, verify=True, where=where).data)


def _write_npy(zf: zipfile.ZipFile, name: str, arr: np.ndarray) -> None:
    with zf.open(name, "w") as fp:
        np.lib.format.write_array(fp, arr, allow_pickle=False)


def _open_zip(file: Path) -> zipfile.ZipFile:
    if not file.is_file():
        raise StoreError(f"no such file: {file}")
    try:
        return zipfile.ZipFile(file, "r")
    except _READ_ERRORS as exc:
        raise CorruptFileError(f"{file} is not a readable .npz/zip archive ({exc})") from None


# Largest member an import reads whole (metadata.json, the index arrays): about 1 KB a
# trajectory, so this admits ~60,000 of them and refuses a decompression bomb before it
# is inflated (a 4 MB file that inflated to 4 GB once took the server to 8 GB).
MAX_MEMBER_BYTES = 64 * 1024 * 1024


def _read_member(zf: zipfile.ZipFile, name: str, file: Path) -> bytes:
    """A member read whole, refused if it declares more than :data:`MAX_MEMBER_BYTES`.

    zipfile stops at the declared size, so a member that lies about it fails its CRC
    check instead of inflating further.
    """
    size = zf.getinfo(name).file_size  # KeyError when missing, as zf.read
    if size > MAX_MEMBER_BYTES:
        raise CorruptFileError(
            f"{file}: {name} inflates to {size / 1e6:.0f} MB, more than the "
            f"{MAX_MEMBER_BYTES / 1e6:.0f} MB an export of this format can need (refused)"
        )
    return zf.read(name)


def _read_metadata(zf: zipfile.ZipFile, file: Path) -> dict[str, Any]:
    try:
        meta = json.loads(_read_member(zf, "metadata.json", file))
    except KeyError:
        raise CorruptFileError(f"{file} has no metadata.json: not an exported dataset") from None
    except (*_READ_ERRORS, UnicodeDecodeError) as exc:
        raise CorruptFileError(f"{file}: metadata.json is damaged ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FILE_FORMAT:
        raise CorruptFileError(f"{file} is not an {FILE_FORMAT} file")
    version = meta.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise CorruptFileError(
            f"{file}: metadata.json has no valid format_version ({version!r}): "
            "the file is damaged or was not written by `dataset export`"
        )
    if version > FILE_VERSION:
        raise SchemaVersionError(
            f"{file} has format version {version}; this smi-console reads up to "
            f"{FILE_VERSION}: upgrade smi-console"
        )
    entries, store = meta.get("trajectories"), meta.get("store")
    if (
        not isinstance(entries, list)
        or not isinstance(store, dict)
        or meta.get("frame_width") != FRAME_WIDTH
    ):
        raise CorruptFileError(
            f"{file}: metadata.json lacks trajectories/store or has another frame width"
        )
    return meta


def _check_index_arrays(zf: zipfile.ZipFile, file: Path, entries: list[Any]) -> None:
    """``steps``, ``labels`` and ``ids`` must agree with metadata.json (and pass their CRC)."""
    try:
        want = {
            "steps.npy": [e["steps"] for e in entries],
            "labels.npy": [e["label"] for e in entries],
            "ids.npy": [e["id"] for e in entries],
        }
        for name, values in want.items():
            data = io.BytesIO(_read_member(zf, name, file))  # whole: zipfile checks the CRC
            got = np.lib.format.read_array(data, allow_pickle=False).tolist()
            if got != values:
                raise CorruptFileError(f"{file}: {name} disagrees with metadata.json")
    except (KeyError, TypeError) as exc:
        raise CorruptFileError(f"{file}: index arrays are missing or incomplete ({exc})") from None
    except _READ_ERRORS as exc:
        raise CorruptFileError(f"{file}: index arrays are damaged ({exc})") from None


def _record(entry: Any, file: Path, index: int, mark_imported: bool) -> TrajectoryRecord:
    try:
        meta = TrajectoryMeta(
            label=entry["label"],
            side=entry["side"],
            support=entry["support"],
            operator=entry["operator"],
            source="imported" if mark_imported else entry["source"],
            seed=entry["seed"],
            onset_step=entry["onset_step"],
            action_step=entry.get("action_step"),  # absent in files from before it
            prior_label=entry["prior_label"],
            tags=tuple(entry["tags"]),
            params=dict(entry["params"]),
            created=float(entry["created"]),
        )
        return TrajectoryRecord(
            id=int(entry["id"]),
            meta=meta,
            deleted=bool(entry["deleted"]),
            steps=int(entry["steps"]),
            signal_sha256=str(entry["signal_sha256"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, SmiError):
            raise
        raise CorruptFileError(
            f"{file}: metadata of trajectory {index} is incomplete ({exc!r})"
        ) from None


def _signals(zf: zipfile.ZipFile, file: Path, entries: list[Any]) -> Iterator[np.ndarray]:
    """Yield each trajectory's signals from ``signals.npy`` without loading the whole array."""
    try:
        steps = [int(e["steps"]) for e in entries]
        with zf.open("signals.npy") as fp:
            _check_header(fp, file, (sum(steps), FRAME_WIDTH))
            for t in steps:
                n = t * FRAME_WIDTH * DTYPE.itemsize
                chunk = fp.read(n)
                if len(chunk) != n:
                    raise CorruptFileError(f"{file}: signals.npy ends early")
                yield np.frombuffer(chunk, DTYPE).reshape(t, FRAME_WIDTH)
            if fp.read(1):  # reading to the end also makes zipfile check the CRC
                raise CorruptFileError(f"{file}: signals.npy is longer than its trajectories")
    except KeyError:
        raise CorruptFileError(f"{file} has no signals.npy") from None
    except _READ_ERRORS as exc:
        raise CorruptFileError(f"{file}: signals are damaged ({exc})") from None


def _check_header(fp: IO[bytes], file: Path, shape: tuple[int, int]) -> None:
    version = np.lib.format.read_magic(fp)
    read = (
        np.lib.format.read_array_header_1_0
        if version == (1, 0)
        else np.lib.format.read_array_header_2_0
    )
    got_shape, fortran, dtype = read(fp)
    if got_shape != shape or fortran or dtype != DTYPE:
        raise CorruptFileError(
            f"{file}: signals.npy is {got_shape} {dtype}, expected {shape} {DTYPE}"
        )
