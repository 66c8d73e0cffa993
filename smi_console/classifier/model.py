"""The paper's contact-motion classifier: MLP encoder → LSTM → classifier and predictor heads.

Default layout (input 301, 681,523 parameters, as in the paper)::

    encoder    Linear(301→216) act Linear(216→216) act        112,104
    lstm       LSTM(216→192), two bias vectors                314,880
    classifier Linear(192→240) act Linear(240→17)              50,417
    predictor  Linear(192→256) act Linear(256→2·301)          204,122

The predictor outputs the mean and (softplus) scale of a diagonal Gaussian over the next
normalised input frame; it only serves the training regulariser of eq. 6.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import torch
from torch import nn
from torch.nn import functional as F

from smi_console.errors import ConfigError, ShapeError

Activation = Literal["relu", "tanh", "silu"]
ACTIVATIONS: tuple[Activation, ...] = ("relu", "tanh", "silu")

LSTMState = tuple[torch.Tensor, torch.Tensor]


MAX_LAYER = 8192  # a sanity bound on layer sizes: larger ones are a corrupt or mistyped config


@dataclass(frozen=True)
class ModelConfig:
    """Layer sizes of :class:`ContactLSTM`."""

    input_dim: int = 301  # width of one frame after modality selection
    n_classes: int = 17  # number of contact-motion classes
    encoder: tuple[int, ...] = (216, 216)  # hidden widths of the MLP encoder
    hidden: int = 192  # LSTM state size
    classifier: tuple[int, ...] = (240,)  # hidden widths of the classifier head
    predictor: tuple[int, ...] = (256,)  # hidden widths of the next-frame predictor head
    activation: Activation = "relu"  # nonlinearity of every MLP layer
    min_scale: float = 1e-3  # floor of the predictor's Gaussian scale (normalised units)

    def __post_init__(self) -> None:
        if self.activation not in ACTIVATIONS:
            raise ConfigError(f"activation must be one of {ACTIVATIONS}, got {self.activation!r}")
        sizes = (self.input_dim, self.n_classes, self.hidden, *self.encoder)
        sizes += (*self.classifier, *self.predictor)
        if any(int(s) < 1 for s in sizes):
            raise ConfigError(f"every layer size must be >= 1, got {self}")
        if any(int(s) > MAX_LAYER for s in sizes):
            raise ConfigError(
                f"every layer size must be <= {MAX_LAYER} (the paper's are 17-602), got {self}"
            )
        if self.n_classes < 2:
            raise ConfigError(f"n_classes must be >= 2, got {self.n_classes}")
        if not self.min_scale > 0:
            raise ConfigError(f"min_scale must be > 0, got {self.min_scale}")
        object.__setattr__(self, "encoder", tuple(int(s) for s in self.encoder))
        object.__setattr__(self, "classifier", tuple(int(s) for s in self.classifier))
        object.__setattr__(self, "predictor", tuple(int(s) for s in self.predictor))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (tuples become lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ModelConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        known = set(cls.__dataclass_fields__)
        extra = set(d) - known
        if extra:
            raise ConfigError(f"unknown model config keys {sorted(extra)}; valid: {sorted(known)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def _act(name: Activation) -> nn.Module:
    return {"relu": nn.ReLU, "tanh": nn.Tanh, "silu": nn.SiLU}[name]()


def _mlp(sizes: list[int], act: Activation, final_act: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if final_act or i < len(sizes) - 2:
            layers.append(_act(act))
    return nn.Sequential(*layers)


@dataclass(frozen=True)
class ModelOutput:
    """What one forward pass returns.

    Attributes:
        logits: ``(B, T, n_classes)`` unnormalised class scores.
        pred_mean: ``(B, T, D)`` predicted mean of the next normalised frame (or ``None``).
        pred_scale: ``(B, T, D)`` predicted scale, ``> 0`` (or ``None``).
        state: the LSTM state ``(h, c)`` after the last step, each ``(1, B, hidden)``.
        features: ``(B, T, hidden)`` LSTM outputs ``h_t``.
    """

    logits: torch.Tensor
    pred_mean: torch.Tensor | None
    pred_scale: torch.Tensor | None
    state: LSTMState
    features: torch.Tensor


class ContactLSTM(nn.Module):
    """Encoder → LSTM → classifier head (+ predictor head for training).

    The input normalisation (per-column mean and standard deviation of the training
    frames) lives in buffers, so the checkpoint, the streaming engine and the ONNX export
    all apply the same one.
    """

    def __init__(self, config: ModelConfig = ModelConfig()) -> None:
        super().__init__()
        self.config = config
        act = config.activation
        self.encoder = _mlp([config.input_dim, *config.encoder], act, final_act=True)
        self.lstm = nn.LSTM(config.encoder[-1], config.hidden, batch_first=True)
        self.classifier = _mlp([config.hidden, *config.classifier, config.n_classes], act, False)
        self.predictor = _mlp([config.hidden, *config.predictor, 2 * config.input_dim], act, False)
        self.register_buffer("input_mean", torch.zeros(config.input_dim))
        self.register_buffer("input_std", torch.ones(config.input_dim))

    def set_normalization(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        """Store the per-column input mean and standard deviation (shape ``(D,)``)."""
        d = self.config.input_dim
        if mean.shape != (d,) or std.shape != (d,):
            raise ShapeError(f"normalisation must be ({d},), got {tuple(mean.shape)}")
        self.input_mean.copy_(mean)
        self.input_std.copy_(std)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """Raw frames (already column-selected) → the normalised model input."""
        return (x - self.input_mean) / self.input_std

    def zero_state(self, batch: int, device: torch.device | None = None) -> LSTMState:
        """The initial LSTM state ``h_0 = c_0 = 0`` for ``batch`` sequences."""
        shape = (1, batch, self.config.hidden)
        dev = device or self.input_mean.device
        return torch.zeros(shape, device=dev), torch.zeros(shape, device=dev)

    def forward(
        self, x: torch.Tensor, state: LSTMState | None = None, *, predict: bool = True
    ) -> ModelOutput:
        """Run a chunk of raw frames.

        Args:
            x: ``(B, T, D)`` raw (column-selected, unnormalised) frames.
            state: LSTM state carried from the previous chunk; ``None`` starts from zero.
            predict: also run the predictor head (training only).
        """
        if x.ndim != 3 or x.shape[-1] != self.config.input_dim:
            raise ShapeError(
                f"expected input (batch, steps, {self.config.input_dim}), got {tuple(x.shape)}"
            )
        z = self.encoder(self.normalize(x))
        feats, (h, c) = self.lstm(z, state)
        logits = self.classifier(feats)
        mean = scale = None
        if predict:
            mean, raw = self.predictor(feats).chunk(2, dim=-1)
            scale = F.softplus(raw) + self.config.min_scale
        return ModelOutput(logits, mean, scale, (h, c), feats)


def count_parameters(model: nn.Module) -> int:
    """Number of trainable parameters (buffers excluded)."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
