"""The record of what a model knew (``trained.json``), and the shipped model's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smi_console.data.trained import TRAINED_FILE, read_trained, signal_key, write_trained
from smi_console.errors import ModelError

DEFAULT_MODEL = Path(__file__).resolve().parents[2] / "smi_console" / "default_model"


def test_round_trip_by_part_and_keys_from_hashes(tmp_path: Path) -> None:
    a, b, c = "a" * 64, "b" * 64, "c" * 64
    write_trained(tmp_path, [a, signal_key(b)], [c])
    assert read_trained(tmp_path, "train") == {signal_key(a), signal_key(b)}
    assert read_trained(tmp_path, "val") == {signal_key(c)}
    assert read_trained(tmp_path) == {signal_key(s) for s in (a, b, c)}
    assert not list(tmp_path.glob("*.tmp"))  # written atomically


def test_the_origin_is_carried_and_a_first_model_is_its_own(tmp_path: Path) -> None:
    first, later = tmp_path / "first", tmp_path / "later"
    first.mkdir()
    later.mkdir()
    write_trained(first, ["a" * 64], ["b" * 64])
    assert read_trained(first, "origin") == read_trained(first)
    write_trained(later, ["a" * 64, "c" * 64], ["b" * 64], read_trained(first, "origin"))
    assert read_trained(later, "origin") == {"a" * 16, "b" * 16}
    assert read_trained(later) == {"a" * 16, "b" * 16, "c" * 16}


def test_no_record_is_none_and_a_broken_one_says_what_to_do(tmp_path: Path) -> None:
    assert read_trained(tmp_path) is None
    (tmp_path / TRAINED_FILE).write_text("{not json")
    with pytest.raises(ModelError, match="delete it"):
        read_trained(tmp_path)


def test_the_shipped_model_knows_every_trajectory_of_its_store() -> None:
    # 1,062 trajectories: the default dataset and the 24 no-touch recordings from rest
    # (REPORT.md); the validation part is the model's own validation split
    train, val = read_trained(DEFAULT_MODEL, "train"), read_trained(DEFAULT_MODEL, "val")
    meta = json.loads((DEFAULT_MODEL / "model.json").read_text())
    assert len(val) == len(meta["metrics"]["validation_ids"]) == 209
    assert len(train) + len(val) == 1062 and not train & val
