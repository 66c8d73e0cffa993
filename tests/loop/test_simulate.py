"""``loop simulate`` at test scale: a real console (HTTP on loopback, the live loop in its
own process, physics, the operator from a TOML file) driven through its API for two rounds
with a small model; each round's store holds exactly what the round reports."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.classifier.model import ModelConfig
from smi_console.classifier.pipeline import TrainRequest, train_model
from smi_console.classifier.train import TrainConfig
from smi_console.cli import main
from smi_console.data.store import Store
from smi_console.errors import ConfigError, StoreError
from smi_console.loop.simulate import LoopConfig, copy_store, original_validation, simulate_loop
from tests.server.conftest import learnable_trajectories

ERIN = Path(__file__).resolve().parents[2] / "docs" / "operators" / "erin.toml"
LIVE = ("push", "no-touch")


@pytest.fixture(scope="module")
def start(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A store of learnable trajectories and a small model trained on it."""
    root = tmp_path_factory.mktemp("loop")
    with Store.create(root / "data") as store:
        store.append_many(learnable_trajectories(CLASS_SLUGS, 3))
    train_model(
        TrainRequest(
            data=root / "data",
            config=TrainConfig(epochs=1, batch_size=16, progress=False, threads=1),
            out=root / "model",
            model=ModelConfig(encoder=(8,), hidden=8, classifier=(8,), predictor=(8,)),
        )
    )
    return root / "data", root / "model"


def test_two_rounds_through_the_console(start: tuple[Path, Path], tmp_path: Path) -> None:
    data, model = start
    with Store.open(data, readonly=True) as store:
        before = store.data_hash()
        n_before = len(store.records())
    cfg = LoopConfig(
        model=model,
        data=data,
        operator=str(ERIN),
        rounds=2,
        per_round=3,
        test_per_class=2,
        epochs=1,
        replay=6,
        work=tmp_path / "work",
        classes=LIVE,
    )
    lines: list[str] = []
    result = simulate_loop(cfg, say=lines.append)
    assert [r.round for r in result.rounds] == [0, 1, 2]
    rounds = [line for line in lines if line.startswith("round ")]
    assert len(rounds) == 3 and rounds[1].startswith("round 1: 3 recordings"), lines
    with Store.open(tmp_path / "work" / "data", readonly=True) as store:
        records = store.records()
    new = [r for r in records if r.id > n_before]
    assert all(r.meta.operator == "erin" and r.meta.source == "recorded" for r in new)
    assert {r.label for r in new} <= set(LIVE)
    assert [r.recordings for r in result.rounds] == [0, 3, 6]
    candidate = tmp_path / "work" / "models" / str(result.rounds[1].candidate) / "model.json"
    replay = json.loads(candidate.read_text())["metrics"]["replay"]
    assert replay["each_epoch"] is True and replay["replayed"] <= 6  # drawn afresh each epoch
    assert len(new) == result.rounds[-1].recordings == 6
    corrections = [r for r in new if "correction" in r.meta.tags]
    assert len(corrections) == sum(r.corrections for r in result.rounds)
    for r in result.rounds[1:]:
        assert r.corrections + r.guided == 3
        assert r.retrain_s is not None and r.retrain_s > 0
        assert 0.5 < r.retrain_rtf < 1.5  # the live loop runs on while the console trains
        assert r.candidate is not None and r.candidate_acc is not None
        assert r.baseline_acc is not None  # measured on the candidate's validation split
        # the verdict: the new recordings read better, the known ones at most 1 point worse
        if r.fresh_after is not None:
            assert r.fresh_val > 0 and all(0.0 <= v <= 1.0 for v in r.fresh_after)
            if r.fresh_after[1] < r.fresh_after[0]:
                assert not r.activated
        else:
            assert r.fresh_val == 0 and r.activated == (r.candidate_acc > r.baseline_acc)
        assert (r.active == r.candidate) == r.activated
        assert 0.0 <= r.live_recognised <= 1.0
        # the candidate is scored on both sets, kept out or not; activated, it is the active
        assert r.candidate_new_operator.n == 2 * len(LIVE)
        assert r.candidate_original.n == result.rounds[0].original.n
        if r.activated:
            assert r.new_operator == r.candidate_new_operator
    # the verdict's new part: every validation recording since the first model, so it grows
    fresh = [r.fresh_val for r in result.rounds[1:]]
    assert fresh == sorted(fresh)
    r0 = result.rounds[0]
    assert r0.new_operator.n == 2 * len(LIVE)  # the held-out set: never recorded
    assert r0.original.n == len(original_validation(model, data))
    with Store.open(data, readonly=True) as store:
        assert store.data_hash() == before  # the given store is only read
    json.dumps(result.to_dict())


def test_copy_and_validation_errors(start: tuple[Path, Path], tmp_path: Path) -> None:
    data, model = start
    copy_store(data, tmp_path / "copy")
    with Store.open(tmp_path / "copy", readonly=True) as a, Store.open(data, readonly=True) as b:
        assert a.data_hash() == b.data_hash()
    with Store.create(tmp_path / "other") as other:
        other.append_many(learnable_trajectories(("push",), 2, seed=9))
    with pytest.raises(StoreError, match="none of the validation trajectories"):
        original_validation(model, tmp_path / "other")
    with pytest.raises(ConfigError, match="unknown or no classes"):
        LoopConfig(model=model, data=data, operator="alice", classes=("jump",))


def test_cli_bad_operator_is_one_line(start: tuple[Path, Path], capsys) -> None:
    data, model = start
    code = main(
        ["loop", "simulate", "--model", str(model), "--data", str(data), "--operator", "zed"]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "operator" in err[0] and "zed" in err[0]
