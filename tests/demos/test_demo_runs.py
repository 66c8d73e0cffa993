"""Demonstration runs through the real skin loop: a task to success, episodes, plots, and
one run per seed being deterministic."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from smi_console.cli import main
from smi_console.demos.goals import tilt_error
from smi_console.demos.runner import DemoConfig, run_demo
from smi_console.demos.tasks import get_task
from smi_console.episodes import read_episodes


def test_make_coffee_with_the_oracle_classifier_from_the_command_line(
    tmp_path: Path, capsys
) -> None:
    """The operator acts only through the skin: the oracle classifier names what the hand
    does, everything else (physics, skin, mapping, IK, grippers) is the live chain."""
    out = tmp_path / "fig8.png"
    code = main(["demo", "coffee", "--model", "oracle", "--json", "--record", str(tmp_path / "ep"),
                 "--plot", str(out)])  # fmt: skip
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    run = doc["runs"][0]
    assert run["success"], run
    assert 20 < run["time_s"] < 150 and run["motions"] >= 11  # at least one per step
    assert run["opposite"] == 0 and run["safety_stops"] == 0
    assert doc["summary"]["successes"] == 1 and doc["summary"]["ci95_low"] > 0.1
    (episode,) = read_episodes(tmp_path / "ep")
    assert episode.summary.meta.task == "coffee" and episode.summary.success
    n = len(episode.t)
    assert abs(n / 100.0 - run["time_s"]) < 2.0  # 100 Hz from the start to the success
    assert episode.frames.shape == (n, 2, 301) and episode.commands.shape == (n, 2, 8)
    cup = episode.objects[:, 0, :3]
    assert np.linalg.norm(cup[-1, :2] - cup[0, :2]) > 0.2  # the cup travelled to the spout
    assert out.stat().st_size > 20_000


def _short(seed: int) -> tuple[dict, np.ndarray]:
    task = get_task("coffee")
    task.time_limit_s = 6.0  # the first steps: enough to diverge if anything is random
    r = run_demo(task, DemoConfig(seed=seed))
    return r.summary(), np.asarray(r.trace.ee)


def test_a_run_is_deterministic_per_seed_and_seeds_differ() -> None:
    a, ee_a = _short(3)
    b, ee_b = _short(3)
    c, ee_c = _short(4)
    assert a == b and np.array_equal(ee_a, ee_b)
    assert not np.array_equal(ee_a, ee_c)


def test_move_the_box_with_both_arms_synchronised_with_the_oracle() -> None:
    """The box is squeezed, lifted and carried by one motion on each patch at once: it ends
    on the goal and was lifted off the table on the way."""
    task = get_task("box")
    heights: list[float] = []
    locked: list[bool] = []
    tilts: list[float] = []

    def on_tick(s, v, n, sc) -> None:
        heights.append(float(v.bodies["box"][2]))
        locked.append(s.base_locked)
        tilts.append(max(float(np.linalg.norm(tilt_error(v, side))) for side in v.home_rot))

    r = run_demo(task, DemoConfig(seed=1), on_tick=on_tick)
    assert r.success, r.summary()
    assert not locked[0] and all(locked[5:])  # no goal moves the base: locked from the first
    both = [m for m in r.motions if m.step == "carry it to the goal"]
    assert {m.side for m in both} == {"left", "right"}
    assert {(m.t0, m.t1) for m in both if m.side == "left"} & {
        (m.t0, m.t1) for m in both if m.side == "right"
    }  # at least one motion on both patches at once
    assert max(heights) - heights[0] > 0.03  # carried, not pushed along the table
    # the grippers start at their home orientation (the operator's reference), and with
    # no misread nothing turns them: the operator never had to turn one back
    assert np.degrees(tilts[0]) < 3.0, np.degrees(tilts[0])
    assert not any(m.motion.startswith("grab") for m in r.motions)
