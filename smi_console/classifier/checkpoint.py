"""Model directories: safetensors weights plus a JSON description; nothing is unpickled.

A model directory holds::

    model.json            layout, class slugs, columns, normalisation, data hash, metrics
    model.safetensors     the trained parameters
    train_state.json      (while/after training) epoch, history, optimizer scalars
    train_state.safetensors  optimizer moments, for ``--resume``
    history.json, learning_curve.png, metrics.json, confusion.json, confusion.png

Files are written to a temporary name and renamed, so a crash never leaves a half-written
checkpoint under the real name.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from smi_console.classifier.model import ContactLSTM, ModelConfig
from smi_console.errors import ModelError, SmiError
from smi_console.skin.frame import FRAME_WIDTH

FORMAT = "smi-console-classifier"
FORMAT_VERSION = 1
MODEL_JSON = "model.json"
MODEL_WEIGHTS = "model.safetensors"
STATE_JSON = "train_state.json"
STATE_WEIGHTS = "train_state.safetensors"
_BUFFERS = ("input_mean", "input_std")


@dataclass(frozen=True)
class ModelInfo:
    """Everything besides the weights that a model directory records.

    Attributes:
        config: the layer layout.
        classes: class slug of each output, in output order.
        columns: indices into the 301-wide frame of the model's input columns.
        modalities: the modalities the columns cover.
        mean: ``(D,)`` input normalisation mean.
        std: ``(D,)`` input normalisation standard deviation.
        frame_width: width of the raw frame the columns index.
        data_hash: hash of the training data (store ids and contents), if known.
        metrics: validation metrics written after training.
        train: the training settings.
        created: ISO-8601 UTC time of saving.
        versions: library versions that wrote it.
    """

    config: ModelConfig
    classes: tuple[str, ...]
    columns: tuple[int, ...]
    modalities: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray
    frame_width: int = FRAME_WIDTH
    data_hash: str | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    train: dict[str, Any] = field(default_factory=dict)
    created: str = ""
    versions: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The JSON document stored as ``model.json``."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "model": self.config.to_dict(),
            "classes": list(self.classes),
            "columns": [int(c) for c in self.columns],
            "modalities": list(self.modalities),
            "frame_width": self.frame_width,
            "normalization": {
                "mean": [float(v) for v in self.mean],
                "std": [float(v) for v in self.std],
            },
            "data_hash": self.data_hash,
            "metrics": self.metrics,
            "train": self.train,
            "created": self.created,
            "versions": self.versions,
        }

    @classmethod
    def from_json(cls, doc: dict[str, Any], where: str) -> ModelInfo:
        """Parse ``model.json``; raises :class:`ModelError` on anything inconsistent."""
        if doc.get("format") != FORMAT:
            raise ModelError(f"{where}: not a classifier model (format {doc.get('format')!r})")
        if int(doc.get("format_version", -1)) > FORMAT_VERSION:
            raise ModelError(
                f"{where}: format version {doc.get('format_version')} is newer than "
                f"this code reads ({FORMAT_VERSION}); upgrade smi-console"
            )
        try:
            config = ModelConfig.from_dict(doc["model"])
            norm = doc["normalization"]
            info = cls(
                config=config,
                classes=tuple(doc["classes"]),
                columns=tuple(int(c) for c in doc["columns"]),
                modalities=tuple(doc["modalities"]),
                mean=np.asarray(norm["mean"], dtype=np.float32),
                std=np.asarray(norm["std"], dtype=np.float32),
                frame_width=int(doc.get("frame_width", FRAME_WIDTH)),
                data_hash=doc.get("data_hash"),
                metrics=dict(doc.get("metrics") or {}),
                train=dict(doc.get("train") or {}),
                created=str(doc.get("created", "")),
                versions=dict(doc.get("versions") or {}),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, SmiError):
                raise ModelError(f"{where}: {exc}") from None
            raise ModelError(f"{where}: missing or malformed field ({exc!r})") from None
        d = config.input_dim
        if len(info.columns) != d or info.mean.shape != (d,) or info.std.shape != (d,):
            raise ModelError(
                f"{where}: input width {d} disagrees with {len(info.columns)} columns / "
                f"normalisation of {info.mean.size}"
            )
        if len(info.classes) != config.n_classes:
            raise ModelError(
                f"{where}: {len(info.classes)} class slugs for {config.n_classes} outputs"
            )
        if not (np.all(np.isfinite(info.mean)) and np.all(np.isfinite(info.std))):
            raise ModelError(f"{where}: the normalisation holds NaN or infinite values")
        if not np.all(info.std > 0):
            raise ModelError(f"{where}: normalisation std must be > 0")
        cols = np.asarray(info.columns)
        if cols.size and (cols.min() < 0 or cols.max() >= info.frame_width):
            raise ModelError(
                f"{where}: column indices must lie in 0..{info.frame_width - 1}, "
                f"got {int(cols.min())}..{int(cols.max())}"
            )
        if len(np.unique(cols)) != cols.size:
            raise ModelError(f"{where}: repeated column indices")
        return info


def versions() -> dict[str, str]:
    """Versions recorded with every checkpoint."""
    import smi_console

    return {
        "smi_console": smi_console.__version__,
        "torch": torch.__version__.split("+")[0],
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def save_tensors(path: Path, tensors: dict[str, torch.Tensor]) -> None:
    """Write ``tensors`` as safetensors to ``path`` atomically."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    save_file({k: v.detach().cpu().contiguous() for k, v in tensors.items()}, str(tmp))
    os.chmod(tmp, 0o644)  # safetensors creates 0600 files; checkpoints are shared artefacts
    os.replace(tmp, path)


def write_json(path: Path, doc: Any) -> None:
    """Write ``doc`` as indented JSON atomically."""
    _atomic_write_text(Path(path), json.dumps(doc, indent=2) + "\n")


def save_model(path: str | Path, model: ContactLSTM, info: ModelInfo) -> Path:
    """Write ``model`` and ``info`` into the directory ``path`` (created if needed)."""
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    weights = {k: v for k, v in model.state_dict().items() if k not in _BUFFERS}
    save_tensors(out / MODEL_WEIGHTS, weights)
    stamp = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    info = replace(info, created=stamp, versions=versions())
    write_json(out / MODEL_JSON, info.to_json())
    return out


def read_info(path: str | Path) -> ModelInfo:
    """Read only ``model.json`` of a model directory."""
    p = Path(path) / MODEL_JSON
    if not p.is_file():
        raise ModelError(f"no model at {Path(path)}: {MODEL_JSON} is missing")
    try:
        doc = json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{p}: corrupt JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise ModelError(f"{p}: expected a JSON object")
    return ModelInfo.from_json(doc, str(p))


def read_tensors(path: Path) -> dict[str, torch.Tensor]:
    """Load a safetensors file; raises :class:`ModelError` if missing or corrupt."""
    if not path.is_file():
        raise ModelError(f"{path} is missing")
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError, RuntimeError) as exc:
        raise ModelError(f"{path}: corrupt or unreadable weights ({exc})") from None


def load_model(path: str | Path) -> tuple[ContactLSTM, ModelInfo]:
    """Load a model directory written by :func:`save_model` (on the CPU, eval mode)."""
    info = read_info(path)
    model = ContactLSTM(info.config)
    tensors = read_tensors(Path(path) / MODEL_WEIGHTS)
    expected = {k: v for k, v in model.state_dict().items() if k not in _BUFFERS}
    missing = sorted(set(expected) - set(tensors))
    extra = sorted(set(tensors) - set(expected))
    if missing or extra:
        raise ModelError(
            f"{path}: weights do not match the layout in {MODEL_JSON} "
            f"(missing {missing[:5]}, unexpected {extra[:5]})"
        )
    for k, v in expected.items():
        if tensors[k].shape != v.shape:
            raise ModelError(
                f"{path}: weight {k} has shape {tuple(tensors[k].shape)}, "
                f"the layout needs {tuple(v.shape)}"
            )
        if not bool(torch.isfinite(tensors[k]).all()):
            raise ModelError(f"{path}: weight {k} holds NaN or infinite values (corrupt file)")
    model.load_state_dict({**tensors, **_buffers(info)}, strict=True)
    model.eval()
    return model, info


def _buffers(info: ModelInfo) -> dict[str, torch.Tensor]:
    return {"input_mean": torch.from_numpy(info.mean), "input_std": torch.from_numpy(info.std)}


def update_metrics(path: str | Path, metrics: dict[str, Any]) -> None:
    """Merge ``metrics`` into the ``metrics`` field of ``model.json``."""
    p = Path(path) / MODEL_JSON
    info = read_info(path)
    doc = info.to_json()
    doc["metrics"] = {**info.metrics, **metrics}
    write_json(p, doc)
