"""LeRobot's own dataset loader, run in a child process, as the export tests use it.

``scripts/setup.sh --dev`` installs lerobot 0.4.4 without its dependencies into
``.venv/lerobot`` (its pins, torch < 2.11 among them, would replace the project's torch),
beside the packages its dataset module imports. Its ``torchvision`` import is the one that
cannot be met: PyPI's torchvision for torch 2.13 is a CUDA build that does not load on
the CPU torch, so :mod:`tests.episodes.lerobot_check` puts an empty stand-in in its place
(LeRobot uses it only for images and videos, which the export has none of).
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

LEROBOT_DIR = Path(sys.prefix) / "lerobot"
NEEDS = ("lerobot", "datasets", "huggingface_hub", "pyarrow", "pandas", "accelerate", "av")
CHECK = Path(__file__).with_name("lerobot_check.py")
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def _missing() -> list[str]:
    sys.path.insert(0, str(LEROBOT_DIR))
    try:
        return [m for m in NEEDS if importlib.util.find_spec(m) is None]
    finally:
        sys.path.remove(str(LEROBOT_DIR))


MISSING = _missing()
HAVE_LEROBOT = not MISSING
# skipped off CI without lerobot; in CI a missing lerobot fails the test instead
MARKS = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not HAVE_LEROBOT and not IN_CI,
        reason=f"lerobot's loader is not installed ({', '.join(MISSING)} missing): "
        "bash scripts/setup.sh --dev",
    ),
]


def load_with_lerobot(tmp: Path, roots: dict[str, Path], probe: dict[str, list[int]]) -> dict:
    """What ``LeRobotDataset(repo_id, root=...)`` sees of each export in ``roots``, offline
    (see lerobot_check.py); ``probe[name]`` lists the frame indices whose items come back."""
    assert HAVE_LEROBOT, f"CI is set but lerobot's loader is missing ({', '.join(MISSING)})"
    env = {
        **os.environ,
        "HF_HUB_OFFLINE": "1",
        "HF_DATASETS_OFFLINE": "1",
        "HF_HOME": str(tmp / "hf-home"),  # the datasets cache, not the user's
        "SMI_LEROBOT_DIR": str(LEROBOT_DIR),
    }
    request = {"roots": {k: str(v) for k, v in roots.items()}, "probe": probe}
    done = subprocess.run(
        [sys.executable, str(CHECK), json.dumps(request)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, f"LeRobot could not load the export:\n{done.stderr[-4000:]}"
    return json.loads(done.stdout.strip().splitlines()[-1])
