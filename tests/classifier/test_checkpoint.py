import json

import numpy as np
import pytest
import torch

from smi_console.classifier.checkpoint import load_model, read_info
from smi_console.errors import ModelError

from .conftest import rand_frames


def test_save_load_round_trip_gives_identical_outputs_and_metadata(trained):
    model_dir, result = trained
    model, info = load_model(model_dir)
    x = torch.from_numpy(rand_frames((2, 30, 301)))
    with torch.no_grad():
        a = result.model(x, predict=True)
        b = model(x, predict=True)
    torch.testing.assert_close(a.logits, b.logits, rtol=0, atol=0)
    torch.testing.assert_close(a.pred_scale, b.pred_scale, rtol=0, atol=0)
    assert info.classes == result.info.classes
    np.testing.assert_array_equal(info.std, result.info.std)
    assert info.train["seed"] == 0 and info.metrics["epochs"] == 3
    assert info.versions["torch"] and info.created


def test_model_json_records_layout_classes_columns_and_normalisation(trained):
    doc = json.loads((trained[0] / "model.json").read_text())
    assert doc["model"]["hidden"] == 16 and len(doc["classes"]) == 4
    assert len(doc["columns"]) == 301 and len(doc["normalization"]["mean"]) == 301
    assert doc["modalities"] == ["force", "proximity", "acceleration"]


def _copy(src, dst):
    dst.mkdir()
    for p in src.iterdir():
        if p.is_file():
            (dst / p.name).write_bytes(p.read_bytes())
    return dst


def test_corrupt_weights_give_a_model_error(trained, tmp_path):
    d = _copy(trained[0], tmp_path / "m")
    raw = (d / "model.safetensors").read_bytes()
    (d / "model.safetensors").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ModelError, match="corrupt"):
        load_model(d)


def test_corrupt_or_foreign_json_gives_a_model_error(trained, tmp_path):
    d = _copy(trained[0], tmp_path / "m")
    (d / "model.json").write_text("{not json")
    with pytest.raises(ModelError, match="corrupt JSON"):
        read_info(d)
    (d / "model.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(ModelError, match="not a classifier model"):
        read_info(d)


def test_weights_that_do_not_match_the_layout_give_a_model_error(trained, tmp_path):
    d = _copy(trained[0], tmp_path / "m")
    doc = json.loads((d / "model.json").read_text())
    doc["model"]["hidden"] = 17
    (d / "model.json").write_text(json.dumps(doc))
    with pytest.raises(ModelError, match="shape"):
        load_model(d)


def test_a_missing_model_directory_says_what_is_missing(tmp_path):
    with pytest.raises(ModelError, match="model.json is missing"):
        load_model(tmp_path / "nothing")
