"""Export a folder of episodes as a LeRobot v3 dataset (the format of lerobot 0.4).

What is written (docs/episodes.md lists the features and their units)::

    OUT/meta/info.json                          codebase_version v3.0, fps, features
    OUT/meta/stats.json                         per-feature statistics over all frames
    OUT/meta/tasks.parquet                      task string (index) -> task_index
    OUT/meta/episodes/chunk-000/file-000.parquet one row per episode: its frame range,
                                                data file, tasks, stats/... columns
    OUT/data/chunk-000/file-000.parquet          one row per frame (more files past
                                                ``data_file_mb``, whole episodes each)
    OUT/README.md                               a dataset card naming ``repo_id``

Written with pyarrow and pandas alone (LeRobot is not needed), into a temporary folder
beside ``OUT`` that is renamed into place at the end. No camera images.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from smi_console.data.schema import fsync
from smi_console.errors import ConfigError, SmiError, StateConflictError, StoreError

from . import stats
from .format import EpisodeMeta
from .lerobot_layout import (
    CHUNKS_SIZE,
    CODEBASE_VERSION,
    DATA_FILE_MB,
    DATA_PATH,
    EPISODES_PATH,
    ROBOT_TYPE,
    TASKS,
    arrow_table,
    dataset_card,
    episode_row,
    frame_columns,
    lerobot_features,
)
from .read import EpisodeSummary, read_episode, summaries


@dataclass(frozen=True)
class ExportReport:
    """What :func:`export_lerobot` wrote.

    Attributes:
        out: the dataset folder.
        episodes: number of episodes.
        frames: number of frames (after the stride).
        fps: the dataset's frame rate.
        stride: every how many ticks of the episodes a frame was taken.
        tasks: the task strings, in ``task_index`` order.
        features: the feature names, in column order.
        data_files: number of data parquet files.
        notes: what was left out, and why.
    """

    out: Path
    episodes: int
    frames: int
    fps: int
    stride: int
    tasks: tuple[str, ...]
    features: tuple[str, ...]
    data_files: int
    notes: tuple[str, ...] = ()


def _check_paths(src: Path, out: Path, force: bool) -> None:
    if not src.is_dir():
        raise StoreError(f"no episodes folder at {src}: give the folder the demos wrote to")
    s, o = src.resolve(), out.resolve()
    if o == s or o.is_relative_to(s):
        raise ConfigError(f"--out {out} lies inside the episodes folder {src}: write it elsewhere")
    if s.is_relative_to(o):
        raise ConfigError(f"--out {out} contains the episodes folder {src}: write it elsewhere")
    if out.exists() or out.is_symlink():
        if not force:
            raise StateConflictError(f"{out} exists: pass --force to replace it, or pick another")
        if out.is_dir() and any(out.iterdir()) and not (out / "meta" / "info.json").is_file():
            raise StateConflictError(
                f"{out} is not empty and not a LeRobot dataset: --force replaces only an earlier "
                "export; remove it yourself if it should go"
            )


def _stride(meta_fps: float, fps: float | None) -> tuple[int, int]:
    want = meta_fps if fps is None else float(fps)
    ratio = meta_fps / want if want > 0 else 0.0
    valid = [d for d in range(1, int(meta_fps) + 1) if meta_fps % d == 0]
    if want <= 0 or abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1 or want % 1:
        raise ConfigError(
            f"--fps {want:g} is not the episodes' {meta_fps:g} Hz divided by a whole number; "
            f"valid: {', '.join(str(v) for v in valid) or 'none (give integral episode fps)'}"
        )
    return round(ratio), round(want)


@dataclass(frozen=True)
class _Plan:
    """What to write: the episodes, the features and how frames are taken."""

    heads: list[EpisodeSummary]
    features: dict[str, dict]
    tasks: list[str]  # in task_index order
    task_of: dict[str, str]  # episode task name -> task string
    stride: int
    fps: int
    file_mb: float

    def task_index(self, meta: EpisodeMeta) -> int:
        return self.tasks.index(self.task_of.get(meta.task, meta.task))


def export_lerobot(
    src: str | Path,
    out: str | Path,
    *,
    fps: float | None = None,
    repo_id: str = "local/smi-episodes",
    tasks: Mapping[str, str] | None = None,
    probs: bool | None = None,
    force: bool = False,
    data_file_mb: float = DATA_FILE_MB,
) -> ExportReport:
    """Write the finished episodes under ``src`` as a LeRobot v3 dataset ``out``.

    Args:
        src: the episodes folder (only read).
        out: the dataset folder to create.
        fps: frame rate of the dataset; the episodes' rate divided by a whole number
            (every that many ticks is kept). Default: the episodes' rate.
        repo_id: the name the dataset card gives it (``LeRobotDataset(repo_id, root=out)``).
        tasks: episode task name -> task string, over :data:`TASKS` (others keep their name).
        probs: include ``observation.probs``; ``None``: when every episode has them.
        force: replace ``out`` if it is an earlier export.
        data_file_mb: start a new data file past this size (MB, uncompressed).
    """
    try:
        import pandas as pd
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise SmiError(
            f"the LeRobot export needs pyarrow and pandas ({exc.name} is missing): "
            ".venv/bin/pip install pyarrow pandas"
        ) from None
    src, out = Path(src), Path(out)
    _check_paths(src, out, force)
    plan, notes = _plan(src, fps, tasks, probs, data_file_mb)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        frames, n_files = _write_data(pa, pq, tmp, plan)
        info = {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": ROBOT_TYPE,
            "total_episodes": len(plan.heads),
            "total_frames": frames,
            "total_tasks": len(plan.tasks),
            "chunks_size": CHUNKS_SIZE,
            "data_files_size_in_mb": plan.file_mb,
            "video_files_size_in_mb": 200,
            "fps": plan.fps,
            "splits": {"train": f"0:{len(plan.heads)}"},
            "data_path": DATA_PATH,
            "video_path": None,
            "features": plan.features,
        }
        _json(tmp / "meta" / "info.json", info)
        tasks_df = pd.DataFrame({"task_index": range(len(plan.tasks))}, index=plan.tasks)
        tasks_df.to_parquet(tmp / "meta" / "tasks.parquet")
        (tmp / "README.md").write_text(dataset_card(repo_id, out.name, info, plan.tasks))
        for f in sorted(tmp.rglob("*"), reverse=True):  # files before their folders
            fsync(f)
        fsync(tmp)
        _replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return ExportReport(
        out=out,
        episodes=len(plan.heads),
        frames=frames,
        fps=plan.fps,
        stride=plan.stride,
        tasks=tuple(plan.tasks),
        features=tuple(plan.features),
        data_files=n_files,
        notes=tuple(notes),
    )


def _plan(src, fps, tasks, probs, file_mb) -> tuple[_Plan, list[str]]:
    heads = summaries(src)
    if not heads:
        raise StoreError(f"nothing to export: {src} has no finished episodes")
    meta = heads[0].meta
    for h in heads[1:]:
        for field in ("fps", "joint_names", "object_names"):
            if getattr(h.meta, field) != getattr(meta, field):
                raise ConfigError(
                    f"episode {h.path.name} has other {field} than {heads[0].path.name}: "
                    "export episodes of one robot set-up and rate together"
                )
    stride, out_fps = _stride(meta.fps, fps)
    notes: list[str] = []
    lacking = [h.path.name for h in heads if not h.has_probs]
    if probs is None:
        probs = not lacking
        if lacking and len(lacking) < len(heads):
            notes.append(
                f"observation.probs left out: {len(lacking)} of {len(heads)} episodes have no "
                f"class probabilities (the oracle): {', '.join(lacking)}"
            )
    elif probs and lacking:
        notes.append(f"observation.probs are zeros in the oracle's {', '.join(lacking)}")
    task_of = {**TASKS, **(tasks or {})}
    task_list = list(dict.fromkeys(task_of.get(h.meta.task, h.meta.task) for h in heads))
    features = lerobot_features(meta, probs=probs)
    return _Plan(heads, features, task_list, task_of, stride, out_fps, file_mb), notes


def _write_data(pa, pq, tmp: Path, plan: _Plan) -> tuple[int, int]:
    """The data files, the episodes file and stats.json; returns the number of frames and
    of data files."""
    rows: list[dict] = []
    per_feature: dict[str, list[stats.Stats]] = {k: [] for k in plan.features}
    writer, file_no, file_bytes, index = None, 0, 0, 0
    try:
        for ep_index, head in enumerate(plan.heads):
            ep = read_episode(head.path)
            task = plan.task_index(ep.meta)
            cols = frame_columns(
                ep,
                stride=plan.stride,
                fps=plan.fps,
                index0=index,
                ep_index=ep_index,
                task_index=task,
            )
            table = arrow_table(pa, cols, plan.features)
            if writer is not None and file_bytes + table.nbytes >= plan.file_mb * 2**20:
                writer.close()
                writer, file_no, file_bytes = None, file_no + 1, 0
            chunk, file = divmod(file_no, CHUNKS_SIZE)
            if writer is None:
                path = tmp / DATA_PATH.format(chunk_index=chunk, file_index=file)
                path.parent.mkdir(parents=True, exist_ok=True)
                writer = pq.ParquetWriter(path, table.schema, compression="snappy")
            writer.write_table(table)
            file_bytes += table.nbytes
            ep_stats = {k: stats.feature_stats(cols[k]) for k in plan.features}
            for k, st in ep_stats.items():
                per_feature[k].append(st)
            row = episode_row(head, ep_index, plan.tasks[task], ep_stats)
            row.update(
                {"length": table.num_rows, "data/chunk_index": chunk, "data/file_index": file}
            )
            row.update({"dataset_from_index": index, "dataset_to_index": index + table.num_rows})
            rows.append(row)
            index += table.num_rows
    finally:
        if writer is not None:
            writer.close()
    table = pa.Table.from_pylist(rows)
    model = table.schema.get_field_index("model")
    table = table.set_column(model, "model", table["model"].cast(pa.string()))  # all None: null
    (tmp / EPISODES_PATH).parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, tmp / EPISODES_PATH, compression="snappy")
    aggregated = {k: stats.aggregate(v) for k, v in per_feature.items()}
    _json(tmp / "meta" / "stats.json", stats.to_json(aggregated))
    return index, file_no + 1


def _json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=4))


def _replace(tmp: Path, out: Path) -> None:
    """Move ``tmp`` to ``out``, an existing ``out`` (checked by ``_check_paths``) last."""
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    if out.exists() or out.is_symlink():
        os.rename(out, old)
    os.rename(tmp, out)
    if old.is_dir() and not old.is_symlink():
        shutil.rmtree(old)
    elif old.exists() or old.is_symlink():
        old.unlink()
