import numpy as np
import pytest
import torch

from smi_console.classifier.checkpoint import load_model
from smi_console.classifier.stream import StreamingClassifier
from smi_console.classifier.trainer import fit
from smi_console.errors import InvalidFrameError, ShapeError
from smi_console.skin.frame import columns_for

from .conftest import CLASSES4, SMALL, quick_config, rand_frames


def _batch_probs(model, info, x):
    cols = np.asarray(info.columns)
    with torch.no_grad():
        logits = model(torch.from_numpy(x[..., cols]), predict=False).logits
    return torch.softmax(logits, -1).numpy()


@pytest.mark.parametrize(
    ("dtype", "engine"),
    [("float32", "numpy"), ("float64", "numpy"), ("float32", "onnxruntime")],
)
def test_streaming_equals_the_batch_model_within_1e_5(trained, dtype, engine):
    model_dir, _ = trained
    stream = StreamingClassifier.load(model_dir, dtype=dtype, engine=engine)
    x = rand_frames((2, 200, 301), seed=1)
    got = stream.run(x.transpose(1, 0, 2)).transpose(1, 0, 2)
    model, info = load_model(model_dir)
    ref = _batch_probs(model, info, x)
    assert np.abs(got - ref).max() < 1e-5
    np.testing.assert_allclose(got.sum(-1), 1.0, atol=1e-5)


def test_streaming_with_excluded_modalities_selects_the_columns_itself(tiny):
    cols = columns_for(exclude=["proximity"])
    r = fit(
        tiny.x,
        tiny.y,
        classes=CLASSES4,
        columns=cols,
        config=quick_config(epochs=1),
        model_config=SMALL,
    )
    stream = StreamingClassifier(r.model, r.info)
    x = rand_frames((2, 50, 301), seed=2)
    got = stream.run(x.transpose(1, 0, 2)).transpose(1, 0, 2)
    assert np.abs(got - _batch_probs(r.model, r.info, x)).max() < 1e-5


@pytest.mark.parametrize("engine", ["numpy", "onnxruntime"])
def test_reset_of_one_side_restarts_only_that_patch(trained, engine):
    stream = StreamingClassifier.load(trained[0], engine=engine)
    x = rand_frames((30, 2, 301), seed=3)
    stream.run(x)
    h_before, _ = stream.state
    stream.reset("right")
    h, c = stream.state
    assert np.all(h[1] == 0) and np.all(c[1] == 0)
    np.testing.assert_array_equal(h[0], h_before[0])
    fresh = StreamingClassifier.load(trained[0])
    np.testing.assert_allclose(stream.step(x[0])[1], fresh.step(x[0])[1], atol=1e-7)
    stream.reset()
    assert not stream.state[0].any()
    assert stream.classes == CLASSES4


def test_streaming_rejects_wrong_shapes_nan_and_out_of_range_frames(trained):
    stream = StreamingClassifier.load(trained[0])
    with pytest.raises(ShapeError, match=r"\(2, 301\)"):
        stream.step(np.zeros((2, 300), np.float32))
    with pytest.raises(ShapeError):
        stream.step(np.zeros(301, np.float32))
    bad = np.zeros((2, 301), np.float32)
    bad[1, 4] = np.nan
    with pytest.raises(InvalidFrameError, match="NaN"):
        stream.step(bad)
    bad[1, 4] = 1.5
    with pytest.raises(InvalidFrameError, match=r"\[0, 1\]"):
        stream.step(bad)
