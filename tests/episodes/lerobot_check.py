"""Run by tests/episodes/lerobot_env.py in a child process: load exports with LeRobot's
``LeRobotDataset`` and print, as one JSON line, what it sees.

Usage: python lerobot_check.py '{"roots": {"name": "/path"}, "probe": {"name": [0, 5]}}'
"""

from __future__ import annotations

import importlib
import importlib.machinery
import json
import os
import sys
import types


def _torchvision_stand_in() -> None:
    """An empty torchvision if the real one cannot be imported (lerobot_env.py says why)."""
    try:
        importlib.import_module("torchvision")
    except Exception:  # absent, or a CUDA build that does not load
        for name in ("torchvision", "torchvision.transforms"):
            mod = types.ModuleType(name)
            mod.__spec__ = importlib.machinery.ModuleSpec(name, None)
            sys.modules[name] = mod
        sys.modules["torchvision"].transforms = sys.modules["torchvision.transforms"]


def _item(ds, i: int) -> dict:
    item = ds[i]
    return {k: v if isinstance(v, str) else v.tolist() for k, v in item.items()}


def main() -> None:
    request = json.loads(sys.argv[1])
    sys.path.insert(0, os.environ["SMI_LEROBOT_DIR"])
    _torchvision_stand_in()
    import lerobot
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    out: dict = {"lerobot": getattr(lerobot, "__version__", None)}
    for name, root in request["roots"].items():
        ds = LeRobotDataset("local/smi-test", root=root)
        eps = ds.meta.episodes
        shifted = LeRobotDataset(
            "local/smi-test", root=root, delta_timestamps={"action": [0.0, 1.0 / ds.fps]}
        )
        out[name] = {
            "fps": ds.fps,
            "num_frames": ds.num_frames,
            "num_episodes": ds.num_episodes,
            "len": len(ds),
            "codebase_version": ds.meta.info["codebase_version"],
            "shapes": {k: list(v) for k, v in ds.meta.shapes.items()},
            "episodes": [
                {
                    "from": e["dataset_from_index"],
                    "to": e["dataset_to_index"],
                    "length": e["length"],
                    "tasks": list(e["tasks"]),
                    "source": e["source"],
                }
                for e in eps
            ],
            "tasks": list(ds.meta.tasks.index),
            "stats_state_mean": ds.meta.stats["observation.state"]["mean"].tolist(),
            "items": {str(i): _item(ds, i) for i in request["probe"].get(name, [])},
            "action_is_pad_last": [
                shifted[e["dataset_to_index"] - 1]["action_is_pad"].tolist() for e in eps
            ],
        }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
