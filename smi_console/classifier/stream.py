"""The live classifier: one hand-written numpy step per 100 Hz tick, state per patch.

Per tick both patches' frames go through the model at once (batch 2). Column selection
and input normalisation are folded into the first encoder layer (a 301-wide weight with
zero rows for excluded columns), and the four LSTM gate matmuls are one matmul of
``[z, h]`` against a stacked ``(4, E + H, H)`` weight with the gates reordered to
``i f o | g``, so one sigmoid covers three gates; each gate's product is small enough
that OpenBLAS runs it on the calling thread. The predictor head is not needed live and is skipped.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
import torch

from smi_console.classifier.checkpoint import ModelInfo, load_model
from smi_console.classifier.model import ContactLSTM
from smi_console.errors import ConfigError, InvalidFrameError, ShapeError
from smi_console.skin.frame import SIDES, side_index, validate_frames

StreamDtype = Literal["float32", "float64"]
StreamEngine = Literal["numpy", "onnxruntime"]


def _linear_layers(seq: torch.nn.Sequential) -> list[torch.nn.Linear]:
    return [m for m in seq if isinstance(m, torch.nn.Linear)]


class StreamingClassifier:
    """Stateful classifier of ``n_streams`` patches (default both: row 0 left, 1 right).

    Args:
        model: a trained :class:`ContactLSTM`.
        info: its :class:`ModelInfo` (classes, columns, normalisation).
        dtype: arithmetic precision of the step.
        n_streams: number of independent streams (patches) per tick.
        validate: check every input for shape, NaN/inf and the [0, 1] range.
        engine: ``numpy`` (the hand-written step) or ``onnxruntime`` (the exported step,
            one thread; float32 only; one C++ call a tick, a shorter latency tail when
            other Python threads compete for the interpreter).
    """

    def __init__(
        self,
        model: ContactLSTM,
        info: ModelInfo,
        *,
        dtype: StreamDtype = "float32",
        n_streams: int = 2,
        validate: bool = True,
        engine: StreamEngine = "numpy",
    ) -> None:
        if dtype not in ("float32", "float64"):
            raise ConfigError(f"dtype must be float32 or float64, got {dtype!r}")
        if engine not in ("numpy", "onnxruntime"):
            raise ConfigError(f"engine must be numpy or onnxruntime, got {engine!r}")
        if engine == "onnxruntime" and dtype != "float32":
            raise ConfigError("the onnxruntime engine runs in float32 only")
        if n_streams < 1:
            raise ConfigError(f"n_streams must be >= 1, got {n_streams}")
        self.info = info
        self.n_streams = n_streams
        self.validate = validate
        self.width = info.frame_width
        self._dt = np.dtype(dtype)
        self._act = info.config.activation
        self._build(model, info)
        self._ort = _ort_session(model, info) if engine == "onnxruntime" else None
        self.engine = engine
        self.reset()

    @classmethod
    def load(cls, model_dir: str | Path, **kw: object) -> StreamingClassifier:
        """Load a model directory (see :func:`load_model`) into a streaming engine."""
        model, info = load_model(model_dir)
        return cls(model, info, **kw)  # type: ignore[arg-type]

    @property
    def classes(self) -> tuple[str, ...]:
        """Class slug of each output column."""
        return self.info.classes

    def _build(self, model: ContactLSTM, info: ModelInfo) -> None:
        def arr(t: torch.Tensor) -> np.ndarray:
            return np.ascontiguousarray(t.detach().cpu().double().numpy())

        enc = _linear_layers(model.encoder)
        mean = info.mean.astype(np.float64)
        std = info.std.astype(np.float64)
        w0 = arr(enc[0].weight) / std[None, :]  # (e1, D)
        b0 = arr(enc[0].bias) - w0 @ mean
        w_full = np.zeros((self.width, w0.shape[0]))
        w_full[np.asarray(info.columns)] = w0.T
        self._enc = [(w_full, b0)] + [(arr(m.weight).T, arr(m.bias)) for m in enc[1:]]
        lstm = model.lstm
        hid = lstm.hidden_size
        order = np.r_[0:hid, hid : 2 * hid, 3 * hid : 4 * hid, 2 * hid : 3 * hid]  # i f o g
        w_ih = arr(lstm.weight_ih_l0)[order]
        w_hh = arr(lstm.weight_hh_l0)[order]
        bias = (arr(lstm.bias_ih_l0) + arr(lstm.bias_hh_l0))[order]
        w_cat = np.concatenate([w_ih, w_hh], axis=1)  # (4H, E + H), rows i f o g
        # one (E + H, H) block per gate: each product stays under OpenBLAS's threading
        # threshold, so no tick waits for a second (possibly descheduled) BLAS thread
        self._w_gates = w_cat.reshape(4, hid, -1).transpose(0, 2, 1)  # (4, E + H, H)
        self._b_gates = bias.reshape(4, 1, hid)
        self._head = [(arr(m.weight).T, arr(m.bias)) for m in _linear_layers(model.classifier)]
        self._hid = hid
        self._e = w_ih.shape[1]
        dt = self._dt

        def cast(a: np.ndarray) -> np.ndarray:  # C order: BLAS's fast path for (2, k) @ (k, n)
            return np.ascontiguousarray(a, dtype=dt)

        self._enc = [(cast(w), cast(b)) for w, b in self._enc]
        self._head = [(cast(w), cast(b)) for w, b in self._head]
        self._w_gates = cast(self._w_gates)
        self._b_gates = self._b_gates.astype(dt)
        self._xh = np.zeros((self.n_streams, self._e + hid), dtype=dt)
        self._gates = np.zeros((4, self.n_streams, hid), dtype=dt)
        self._c = np.zeros((self.n_streams, hid), dtype=dt)

    def reset(self, side: str | int | None = None) -> None:
        """Zero the state of one stream (``"left"``, ``"right"`` or a row) or of all."""
        if side is None:
            self._xh[:, self._e :] = 0.0
            self._c[:] = 0.0
            return
        row = side_index(side) if isinstance(side, str) else int(side)
        if not 0 <= row < self.n_streams:
            raise ConfigError(f"stream row must lie in [0, {self.n_streams}), got {row}")
        self._xh[row, self._e :] = 0.0
        self._c[row] = 0.0

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the LSTM state ``(h, c)``, each ``(n_streams, hidden)``."""
        return self._xh[:, self._e :].copy(), self._c.copy()

    def _apply_act(self, z: np.ndarray) -> np.ndarray:
        if self._act == "relu":
            return np.maximum(z, 0.0, out=z)
        if self._act == "tanh":
            return np.tanh(z, out=z)
        return z * (0.5 * np.tanh(0.5 * z) + 0.5)

    def _check(self, frames: np.ndarray) -> np.ndarray:
        x = np.asarray(frames)
        if x.shape != (self.n_streams, self.width):
            raise ShapeError(
                f"expected frames of shape ({self.n_streams}, {self.width}) "
                f"(rows {', '.join(SIDES[: self.n_streams])}), got {x.shape}"
            )
        if not (x.min() >= 0.0 and x.max() <= 1.0):  # false for NaN as well
            validate_frames(x, width=self.width)
            raise InvalidFrameError("frames must be finite and within [0, 1]")
        return x

    def step(self, frames: np.ndarray) -> np.ndarray:
        """Advance every stream by one tick.

        Args:
            frames: ``(n_streams, 301)`` raw frames in [0, 1] (row 0 left, row 1 right).

        Returns:
            ``(n_streams, n_classes)`` class probabilities.
        """
        x = self._check(frames) if self.validate else frames
        if self._ort is not None:
            return self._step_ort(x)
        z = x.astype(self._dt, copy=False)
        for w, b in self._enc:
            z = self._apply_act(np.add(z @ w, b))
        e = self._e
        xh, g = self._xh, self._gates
        xh[:, :e] = z
        np.matmul(xh, self._w_gates, out=g)  # (4, n, H): i f o g
        g += self._b_gates
        sig = g[:3]
        np.multiply(sig, 0.5, out=sig)
        np.tanh(sig, out=sig)
        sig *= 0.5
        sig += 0.5
        np.tanh(g[3], out=g[3])
        c = self._c
        c *= g[1]
        c += g[0] * g[3]
        h = xh[:, e:]
        np.tanh(c, out=h)
        h *= g[2]
        out = h
        last = len(self._head) - 1
        for i, (w, b) in enumerate(self._head):
            out = np.add(out @ w, b)
            if i < last:
                out = self._apply_act(out)
        out -= out.max(axis=1, keepdims=True)
        np.exp(out, out=out)
        out /= out.sum(axis=1, keepdims=True)
        return out

    def _step_ort(self, x: np.ndarray) -> np.ndarray:
        e = self._e
        h = self._xh[:, e:]
        probs, h_next, c_next = self._ort.run(
            None,
            {
                "frames": x.astype(np.float32, copy=False),
                "h": np.ascontiguousarray(h),
                "c": self._c,
            },
        )
        h[:] = h_next
        self._c[:] = c_next
        return probs

    def run(self, frames: np.ndarray) -> np.ndarray:
        """Step through ``(T, n_streams, 301)`` frames; returns ``(T, n_streams, C)``."""
        return np.stack([self.step(f) for f in np.asarray(frames)])


def _ort_session(model: ContactLSTM, info: ModelInfo):
    import io

    from smi_console.classifier.export import export_step, onnx_session

    buf = io.BytesIO()
    export_step(model, info, buf)
    return onnx_session(buf.getvalue())
