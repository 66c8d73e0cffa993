"""ONNX export of the streaming step, with the LSTM state as explicit inputs/outputs.

The exported graph maps ``(frames (B, 301), h (B, H), c (B, H))`` to
``(probs (B, C), h_next, c_next)``: column selection, normalisation, encoder, one LSTM
step and the classifier head. ``B`` is dynamic (2 for both patches).
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from smi_console.classifier.checkpoint import ModelInfo, load_model
from smi_console.classifier.model import ContactLSTM
from smi_console.errors import ModelError

ONNX_FILE = "stream_step.onnx"
INPUT_NAMES = ("frames", "h", "c")
OUTPUT_NAMES = ("probs", "h_next", "c_next")


class StreamStep(nn.Module):
    """One streaming tick of a :class:`ContactLSTM` as a pure function of its state."""

    def __init__(self, model: ContactLSTM, info: ModelInfo) -> None:
        super().__init__()
        self.model = model
        self.register_buffer("columns", torch.as_tensor(np.asarray(info.columns), dtype=torch.long))
        self.hidden = model.config.hidden

    def forward(
        self, frames: torch.Tensor, h: torch.Tensor, c: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        m = self.model
        x = m.normalize(torch.index_select(frames, 1, self.columns))
        z = m.encoder(x)
        lstm = m.lstm
        gates = (
            z @ lstm.weight_ih_l0.T + lstm.bias_ih_l0 + h @ lstm.weight_hh_l0.T + lstm.bias_hh_l0
        )
        i, f, g, o = gates.chunk(4, dim=1)
        c_next = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        h_next = torch.sigmoid(o) * torch.tanh(c_next)
        probs = torch.softmax(m.classifier(h_next), dim=1)
        return probs, h_next, c_next


def export_onnx(model_dir: str | Path, out: str | Path | None = None, *, opset: int = 17) -> Path:
    """Write the streaming step of the model in ``model_dir`` as ONNX.

    Args:
        model_dir: a model directory.
        out: the ``.onnx`` file (default ``model_dir/stream_step.onnx``).
        opset: ONNX opset version.
    """
    model, info = load_model(model_dir)
    path = Path(out) if out is not None else Path(model_dir) / ONNX_FILE
    return export_step(model, info, path, opset=opset)


def export_step(
    model: ContactLSTM, info: ModelInfo, path: Path | io.BytesIO, *, opset: int = 17
) -> Path | io.BytesIO:
    """Export ``model``'s streaming step to ``path`` or a buffer (TorchScript-based exporter)."""
    step = StreamStep(model.cpu().eval(), info).eval()
    hid = model.config.hidden
    args = (torch.rand(2, info.frame_width), torch.zeros(2, hid), torch.zeros(2, hid))
    axes = {name: {0: "batch"} for name in (*INPUT_NAMES, *OUTPUT_NAMES)}
    if isinstance(path, Path):
        path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation notice
        torch.onnx.export(
            step,
            args,
            path if isinstance(path, io.BytesIO) else str(path),
            input_names=list(INPUT_NAMES),
            output_names=list(OUTPUT_NAMES),
            dynamic_axes=axes,
            opset_version=opset,
            dynamo=False,
        )
    return path


def onnx_session(path: str | Path | bytes):
    """An onnxruntime session on one thread (latency, not throughput), from a file or bytes."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    try:
        src = path if isinstance(path, bytes) else str(path)
        return ort.InferenceSession(src, opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own exception types
        where = "the model bytes" if isinstance(path, bytes) else str(path)
        raise ModelError(f"{where}: not a loadable ONNX model ({exc})") from None


def check_onnx(path: str | Path, model: ContactLSTM, info: ModelInfo, steps: int = 50) -> float:
    """Run the ONNX step and the torch step on the same random stream; max |difference|."""
    sess = onnx_session(path)
    step = StreamStep(model.cpu().eval(), info).eval()
    gen = torch.Generator().manual_seed(0)
    hid = model.config.hidden
    h = torch.zeros(2, hid)
    c = torch.zeros(2, hid)
    hn, cn = h.numpy(), c.numpy()
    worst = 0.0
    with torch.no_grad():
        for _ in range(steps):
            x = torch.rand(2, info.frame_width, generator=gen)
            p, h, c = step(x, h, c)
            po, hn, cn = sess.run(None, {"frames": x.numpy(), "h": hn, "c": cn})
            worst = max(
                worst, float(np.abs(po - p.numpy()).max()), float(np.abs(hn - h.numpy()).max())
            )
    return worst
