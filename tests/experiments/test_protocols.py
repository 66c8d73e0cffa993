import json
from pathlib import Path

import pytest

from smi_console.classes import TORQUE_CLASSES
from smi_console.classifier.synthetic import synthetic_dataset
from smi_console.cli import main
from smi_console.data import Store, TrajectoryMeta
from smi_console.errors import UnknownNameError
from smi_console.experiments.jobs import Job
from smi_console.experiments.presets import PRESETS, get_preset
from smi_console.experiments.protocols import build_jobs, datasets_for, train_job


def test_the_paper_preset_has_the_papers_protocol():
    p = get_preset("paper")
    assert (p.seeds, p.epochs, p.support_epochs, p.support_per_class) == (9, 200, 150, 25)
    jobs = build_jobs("modality", p, {"default": Path("d")})
    assert len(jobs) == 36  # 4 conditions x 9 seeds, as in the paper
    assert {j.condition for j in jobs} == {"all", "no-force", "no-proximity", "no-acceleration"}
    excluded = {j.condition: j.params.get("exclude") for j in jobs}
    assert excluded["no-proximity"] == ["proximity"] and excluded["all"] is None
    assert len({j.key for j in jobs}) == 36


def test_support_runs_the_six_torque_classes_on_two_separate_datasets():
    p = get_preset("paper")
    specs = datasets_for("support", p)
    assert [(s.support, s.per_class, s.classes) for s in specs] == [
        ("elastomer", 25, TORQUE_CLASSES),
        ("pla", 25, TORQUE_CLASSES),
    ]
    dirs = {"torque-elastomer": Path("e"), "torque-pla": Path("p")}
    jobs = build_jobs("support", p, dirs)
    assert {j.params["epochs"] for j in jobs} == {150}
    assert {j.params["data"] for j in jobs if j.condition == "pla"} == {"p"}


def test_regularizer_and_operator_conditions():
    p = PRESETS["local"]
    reg = build_jobs("regularizer", p, {"default": Path("d")}, seeds=2)
    assert sorted({j.params["gamma"] for j in reg}) == [0.0, 0.02]
    ops = build_jobs("operators", p, {"default": Path("d")}, seeds=1, operators=["a", "b", "c"])
    assert [j.params["val_operator"] for j in ops] == ["a", "b", "c"]
    with pytest.raises(UnknownNameError, match="modality, support"):
        build_jobs("colour", p, {})


@pytest.mark.slow
def test_quick_support_experiment_runs_end_to_end_and_resumes(tmp_path, capsys):
    out = tmp_path / "support"
    argv = ["experiment", "support", "--preset", "quick", "--out", str(out), "--json"]
    assert main(argv) == 0
    table = json.loads(capsys.readouterr().out)
    assert [r["condition"] for r in table["rows"]] == ["elastomer", "pla"]
    assert all(0.0 <= r["mean"] <= 1.0 for r in table["rows"])
    for name in ("summary.md", "curves.json", "support.png", "support-accel.png", "table.json"):
        assert (out / name).stat().st_size > 100, name
    assert len(list((out / "jobs").glob("*.json"))) == 4  # 2 supports x 2 seeds
    curves = json.loads((out / "curves.json").read_text())
    assert all(
        len(c["curves"]["val_acc"]) == PRESETS["quick"].support_epochs for c in curves.values()
    )
    # a second run finds every job done and the datasets in place: nothing is redone
    stamp = {p.name: p.stat().st_mtime_ns for p in (out / "jobs").glob("*.json")}
    assert main(argv) == 0
    assert stamp == {p.name: p.stat().st_mtime_ns for p in (out / "jobs").glob("*.json")}


SMALL_CLASSES = ("torque-left", "grab-right", "push", "no-touch")
SMALL_STEPS = 30


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory):
    d = synthetic_dataset(20, SMALL_STEPS, n_classes=4, seed=3, onset_range=(3, 8))
    path = tmp_path_factory.mktemp("store") / "data"
    with Store.create(path, steps=SMALL_STEPS) as store:
        store.append_many(
            (
                d.x[i],
                TrajectoryMeta(
                    label=SMALL_CLASSES[int(d.y[i])],
                    side="left",
                    operator="bob" if i % 2 else "alice",
                    seed=i,
                    onset_step=int(d.onsets[i]),
                    action_step=int(d.onsets[i]) + 5,
                ),
            )
            for i in range(20)
        )
    return path


def test_a_training_job_reports_the_ceiling_of_its_validation_split(store_dir, tmp_path):
    model = {"encoder": [8, 8], "hidden": 8, "classifier": [8], "predictor": [8]}
    params = {"data": str(store_dir), "epochs": 1, "model": model, "classes": list(SMALL_CLASSES)}
    params["batch_size"] = 8
    result = train_job(Job("t", "c", 0, {**params, "val_operator": "bob"}), str(tmp_path))
    with Store.open(store_dir, readonly=True) as store:
        metas = [r.meta for r in store.records() if r.meta.operator == "bob"]
    assert len(metas) == 10
    expected = sum(SMALL_STEPS - m.action_step for m in metas) / (SMALL_STEPS * len(metas))
    assert result.metrics["ceiling"] == pytest.approx(expected)
    assert 0.0 <= result.metrics["acc_after_action"] <= 1.0
    assert 0.0 <= result.metrics["last_step_acc"] <= 1.0
