"""The LeRobot v3 layout (lerobot 0.4): paths, features, frame columns, episode rows.

Learnt from lerobot's ``datasets/utils.py`` and ``lerobot_dataset.py`` (0.4.4), not
copied: ``meta/info.json`` lists the features (``dtype``, ``shape``, ``names``) with the
five standard ones last; a data row per frame, vectors as fixed-size float32 lists; an
episodes row per episode with its ``dataset_from_index``/``dataset_to_index`` range, its
data file and ``stats/<feature>/<stat>`` columns.
"""

from __future__ import annotations

import json

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.skin.frame import CHANNELS, N_CELLS, SIDES

from .format import EpisodeMeta
from .read import Episode, EpisodeSummary

CODEBASE_VERSION = "v3.0"
ROBOT_TYPE = "smi_dual_arm_mobile"
CHUNKS_SIZE = 1000  # files per chunk folder (LeRobot's default)
DATA_FILE_MB = 100  # a data file is closed past this many MB (uncompressed, LeRobot's default)
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-000/file-000.parquet"
TASKS: dict[str, str] = {"coffee": "make coffee", "box": "move box", "cart": "push cart"}
POSE = ("x", "y", "z", "qw", "qx", "qy", "qz")
_INDEX = {"dtype": "int64", "shape": [1], "names": None}
DEFAULT_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": _INDEX,
    "episode_index": _INDEX,
    "index": _INDEX,
    "task_index": _INDEX,
}


def vector(names: list[str]) -> dict:
    """A float32 vector feature with one name per element."""
    return {"dtype": "float32", "shape": [len(names)], "names": names}


def lerobot_features(meta: EpisodeMeta, *, probs: bool) -> dict[str, dict]:
    """The ``info.json`` features of an export of episodes described by ``meta``."""
    from smi_console.control.mapping import COMMAND_NAMES

    grip_wheel = [f"{s}_{k}" for k in ("gripper", "wheel") for s in SIDES]
    feats = {"observation.state": vector([*meta.joint_names, *grip_wheel])}
    if meta.joint_names:
        feats["observation.velocity"] = vector(list(meta.joint_names))
    cells = [f"{s}.c{c:02d}.{ch}" for s in SIDES for c in range(N_CELLS) for ch in CHANNELS]
    feats["observation.skin"] = vector(cells)
    if probs:
        feats["observation.probs"] = vector([f"{s}.{c}" for s in SIDES for c in CLASS_SLUGS])
    if meta.object_names:
        feats["observation.objects"] = vector([f"{o}.{p}" for o in meta.object_names for p in POSE])
    feats["action"] = vector([f"{s}.{c}" for s in SIDES for c in COMMAND_NAMES])
    return {**feats, **DEFAULT_FEATURES}


def frame_columns(
    ep: Episode, *, stride: int, fps: int, index0: int, ep_index: int, task_index: int
) -> dict[str, np.ndarray]:
    """The frames of ``ep`` as columns (every ``stride``-th tick), one per feature."""
    sel = slice(None, None, stride)
    n = len(ep.t[sel])
    probs = ep.probs if ep.probs is not None else np.zeros((ep.n_frames, 2, len(CLASS_SLUGS)))
    frame = np.arange(n, dtype=np.int64)
    return {
        "observation.state": np.concatenate([ep.qpos[sel], ep.gripper[sel], ep.wheels[sel]], 1),
        "observation.velocity": ep.qvel[sel],
        "observation.skin": ep.frames[sel].reshape(n, -1),
        "observation.probs": probs[sel].reshape(n, -1),
        "observation.objects": ep.objects[sel].reshape(n, -1),
        "action": ep.commands[sel].reshape(n, -1),
        "timestamp": (frame / fps).astype(np.float32),
        "frame_index": frame,
        "episode_index": np.full(n, ep_index, np.int64),
        "index": index0 + frame,
        "task_index": np.full(n, task_index, np.int64),
    }


def arrow_table(pa, cols: dict[str, np.ndarray], features: dict[str, dict]):
    """The columns as a pyarrow table: vectors as fixed-size lists, in feature order."""
    arrays = []
    for key, ft in features.items():
        a = np.ascontiguousarray(cols[key], dtype=ft["dtype"])
        if key in DEFAULT_FEATURES:
            arrays.append(pa.array(a))
        else:
            arrays.append(
                pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1)), ft["shape"][0])
            )
    return pa.Table.from_arrays(arrays, names=list(features))


def episode_row(head: EpisodeSummary, ep_index: int, task: str, ep_stats: dict) -> dict:
    """The episode's row of ``meta/episodes`` but for its frame range and data file."""
    row = {
        "episode_index": ep_index,
        "tasks": [task],
        "meta/episodes/chunk_index": 0,
        "meta/episodes/file_index": 0,
        # where it came from (columns LeRobot keeps but does not use)
        "source": head.path.name,
        "success": head.success,
        "seed": head.meta.seed,
        "operator": head.meta.operator,
        "model": head.meta.model,
        "support": head.meta.support,
    }
    for key, st in ep_stats.items():
        for name, value in st.items():
            row[f"stats/{key}/{name}"] = value.tolist()
    return row


def dataset_card(repo_id: str, name: str, info: dict, tasks: list[str]) -> str:
    """``README.md``: the Hub's dataset card (LeRobot's front matter) with a loading snippet."""
    return f"""---
license: apache-2.0
task_categories:
- robotics
tags:
- LeRobot
- smi-console
configs:
- config_name: default
  data_files: data/*/*.parquet
---

# {repo_id}

Demonstrations of the SMI dual-arm mobile manipulator (MuJoCo), operated through two
skin patches, exported by `smi-console episodes export`: {info["total_episodes"]} episodes,
{info["total_frames"]} frames at {info["fps"]} Hz, tasks: {", ".join(json.dumps(t) for t in tasks)}.
No camera images.

```python
from lerobot.datasets.lerobot_dataset import LeRobotDataset

dataset = LeRobotDataset("{repo_id}", root="{name}")
```
"""
