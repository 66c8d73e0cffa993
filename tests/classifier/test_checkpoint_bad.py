"""A broken model is refused with one clear line by every command that loads it."""

import json

import numpy as np
import pytest
from safetensors.numpy import load_file, save_file

from smi_console.classifier.checkpoint import load_model
from smi_console.cli import main
from smi_console.errors import ModelError
from smi_console.server.bootstrap import shipped_model_dir


@pytest.fixture
def model_dir(tmp_path):
    src = shipped_model_dir()
    assert src is not None, "the package ships a default model"
    out = tmp_path / "model"
    out.mkdir()
    for name in ("model.json", "model.safetensors"):
        (out / name).write_bytes((src / name).read_bytes())
    return out


def _edit_json(path, edit):
    doc = json.loads((path / "model.json").read_text())
    edit(doc)
    (path / "model.json").write_text(json.dumps(doc))


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d["normalization"]["mean"].__setitem__(3, float("nan")), "NaN"),
        (lambda d: d["columns"].__setitem__(0, 999), "column"),
        (lambda d: d["model"].__setitem__("hidden", 10**7), "<= 8192"),
    ],
)
def test_a_broken_model_json_is_refused_naming_the_problem(model_dir, edit, words):
    _edit_json(model_dir, edit)
    with pytest.raises(ModelError, match=words):
        load_model(model_dir)


def test_nan_weights_are_refused_naming_the_tensor(model_dir):
    tensors = load_file(str(model_dir / "model.safetensors"))
    name = sorted(tensors)[len(tensors) // 2]
    t = tensors[name].copy()
    t.flat[t.size // 2] = np.nan
    tensors[name] = t
    save_file(tensors, str(model_dir / "model.safetensors"))
    with pytest.raises(ModelError, match=name):
        load_model(model_dir)


def test_evaluate_on_a_broken_model_says_so_and_exits_non_zero(model_dir, tmp_path, capsys):
    _edit_json(model_dir, lambda d: d["normalization"]["std"].__setitem__(0, float("nan")))
    code = main(["evaluate", "--model", str(model_dir), "--data", str(tmp_path / "none")])
    err = capsys.readouterr().err
    assert code != 0 and "NaN" in err and "Traceback" not in err
