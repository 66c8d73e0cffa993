"""LeRobot's own ``LeRobotDataset`` loads the export (offline, lerobot 0.4.4): shapes, fps,
frame counts, episode boundaries and values, at 100 Hz in one data file and at 20 Hz
spread over several."""

from __future__ import annotations

import numpy as np

from smi_console.episodes import read_episodes
from smi_console.episodes.lerobot import export_lerobot

from .conftest import EPISODES, JOINTS, OBJECTS
from .lerobot_env import MARKS, load_with_lerobot

pytestmark = MARKS

LENGTHS = [n for _, n, _ in EPISODES]


def test_lerobots_dataset_class_loads_the_export(episodes, tmp_path):
    full = export_lerobot(episodes, tmp_path / "full", repo_id="local/smi-test")
    assert full.data_files == 1
    # 20 Hz, and a data file per episode (a tiny file size): boundaries across files too
    small = export_lerobot(episodes, tmp_path / "small", fps=20, data_file_mb=0.01)
    assert small.data_files == 3
    small_lengths = [len(range(0, n, 5)) for n in LENGTHS]
    starts = np.cumsum([0, *LENGTHS])
    small_starts = np.cumsum([0, *small_lengths])
    probe = {
        "full": sorted({0, *(starts[1:] - 1).tolist(), *starts[:-1].tolist(), 200}),
        "small": sorted({*(small_starts[1:] - 1).tolist(), *small_starts[:-1].tolist()}),
    }
    seen = load_with_lerobot(tmp_path, {"full": full.out, "small": small.out}, probe)

    eps = read_episodes(episodes)
    for name, fps, lengths, stride in (("full", 100, LENGTHS, 1), ("small", 20, small_lengths, 5)):
        ds = seen[name]
        assert ds["codebase_version"] == "v3.0"
        assert ds["fps"] == fps
        assert ds["num_frames"] == ds["len"] == sum(lengths)
        assert ds["num_episodes"] == 3
        assert ds["shapes"]["observation.skin"] == [602]
        assert ds["shapes"]["observation.state"] == [len(JOINTS) + 4]
        assert ds["shapes"]["observation.probs"] == [34]
        assert ds["shapes"]["observation.objects"] == [7 * len(OBJECTS)]
        assert ds["shapes"]["action"] == [16]
        bounds = np.cumsum([0, *lengths])
        assert [(e["from"], e["to"]) for e in ds["episodes"]] == list(
            zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True)
        )
        assert [e["length"] for e in ds["episodes"]] == lengths
        assert [e["tasks"] for e in ds["episodes"]] == [
            ["make coffee"],
            ["move box"],
            ["push cart"],
        ]
        assert ds["tasks"] == ["make coffee", "move box", "push cart"]
        # the last frame of each episode has no next action: LeRobot pads it
        assert ds["action_is_pad_last"] == [[False, True]] * 3
        for key, item in ds["items"].items():
            i = int(key)
            k = int(np.searchsorted(bounds, i, side="right") - 1)
            tick = (i - bounds[k]) * stride
            assert item["episode_index"] == k, (name, i)
            assert item["frame_index"] == i - bounds[k]
            assert item["index"] == i
            assert item["timestamp"] == np.float32((i - bounds[k]) / fps)
            assert item["task"] == ds["tasks"][k]
            assert len(item["observation.skin"]) == 602
            np.testing.assert_allclose(item["observation.skin"], eps[k].frames[tick].reshape(-1))
            np.testing.assert_allclose(
                item["action"], eps[k].commands[tick].reshape(-1), rtol=1e-6, atol=1e-7
            )
            state = np.hstack([eps[k].qpos[tick], eps[k].gripper[tick], eps[k].wheels[tick]])
            np.testing.assert_allclose(item["observation.state"], state, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(
        seen["full"]["stats_state_mean"],
        np.concatenate([np.hstack([e.qpos, e.gripper, e.wheels]) for e in eps]).mean(0),
        rtol=1e-5,
        atol=1e-6,
    )
