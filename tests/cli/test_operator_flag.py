"""``--operator NAME|PATH.toml`` through the real commands: generate and teleop."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np

from smi_console.cli import main
from smi_console.data.store import Store

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = "docs/operators/erin.toml"  # relative, as docs/operators.md shows it


def test_generate_stores_the_toml_operators_name_from_the_worker_processes(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the relative path resolves in the spawned workers too
    out = tmp_path / "erin"
    argv = ["generate", "--out", str(out), "--per-class", "1", "--classes", "push,pull"]
    argv += ["--operators", f"alice,{EXAMPLE}", "--workers", "2", "--no-progress"]
    assert main(argv) == 0
    with Store.open(out, readonly=True) as store:
        recs = store.arrays()[2]
    assert sorted((r.label, r.meta.operator) for r in recs) == [("pull", "erin"), ("push", "alice")]
    erin = next(r for r in recs if r.meta.operator == "erin")
    assert erin.meta.source == "sim" and EXAMPLE not in json.dumps(erin.meta.params)
    # a rerun knows the stored trajectories by the file's operator name: nothing to add
    assert main(argv) == 0
    with Store.open(out, readonly=True) as store:
        assert len(store.arrays()[2]) == 2


def test_generate_with_a_bad_operator_file_says_one_line_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "zoe.toml"
    bad.write_text("force = 12\ntremor_g = 0.5\n")
    out = tmp_path / "out"
    argv = ["generate", "--out", str(out), "--per-class", "1", "--classes", "push"]
    assert main([*argv, "--operator", str(bad), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"operator file {bad}: tremor_g = 0.5 is out of range" in err
    assert not out.exists()


def test_teleop_builds_the_operators_hand_and_uses_its_habits(tmp_path, monkeypatch):
    from smi_console.sources import sim

    scenes, asked = [], []
    build, get = sim.build_teleop_scene, sim.get_operator

    def spy_build(*args, **kwargs):
        scenes.append(build(*args, **kwargs))
        return scenes[-1]

    def spy_get(name: str):
        asked.append(name)
        return get(name)

    monkeypatch.setattr(sim, "build_teleop_scene", spy_build)
    monkeypatch.setattr(sim, "get_operator", spy_get)
    script = tmp_path / "s.json"
    steps = [{"patch": "right", "motion": "push", "duration": 0.3},
             {"patch": "left", "motion": "push", "duration": 0.3, "operator": "bruno"}]  # fmt: skip
    script.write_text(json.dumps(steps))
    argv = ["teleop", "--script", str(script), "--json", "--out", str(tmp_path / "o.json")]
    assert main([*argv, "--operator", str(ROOT / EXAMPLE)]) == 0
    assert asked == [str(ROOT / EXAMPLE), "bruno"]  # a step's own operator stays its own
    model = scenes[0].model
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "right_hand_palm")
    assert np.isclose(model.geom_size[palm][0], 0.079 / 2)  # erin's palm width
