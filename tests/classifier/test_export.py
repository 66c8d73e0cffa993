import numpy as np

from smi_console.classifier.checkpoint import load_model
from smi_console.classifier.export import check_onnx, export_onnx, onnx_session
from smi_console.classifier.stream import StreamingClassifier

from .conftest import rand_frames


def test_onnx_step_with_explicit_state_equals_torch(trained, tmp_path):
    model_dir, _ = trained
    path = export_onnx(model_dir, tmp_path / "step.onnx")
    model, info = load_model(model_dir)
    assert check_onnx(path, model, info, steps=40) < 1e-5


def test_onnx_step_equals_the_streaming_engine_over_a_stream(trained, tmp_path):
    model_dir, _ = trained
    sess = onnx_session(export_onnx(model_dir, tmp_path / "step.onnx"))
    stream = StreamingClassifier.load(model_dir)
    names = [i.name for i in sess.get_inputs()]
    assert names == ["frames", "h", "c"]
    h = np.zeros((2, 16), np.float32)
    c = np.zeros((2, 16), np.float32)
    for f in rand_frames((60, 2, 301), seed=4):
        p_onnx, h, c = sess.run(None, {"frames": f, "h": h, "c": c})
        assert np.abs(p_onnx - stream.step(f)).max() < 1e-5
