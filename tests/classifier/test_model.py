import pytest
import torch

from smi_console.classifier.model import ContactLSTM, ModelConfig, count_parameters
from smi_console.errors import ConfigError, ShapeError


def test_default_model_has_the_papers_681523_parameters():
    assert count_parameters(ContactLSTM()) == 681_523


def test_default_layout_is_301_216_216_lstm_192_heads_240_17_and_256_602():
    m = ContactLSTM()
    shapes = [tuple(p.shape) for p in m.parameters()]
    assert (216, 301) in shapes and (216, 216) in shapes
    assert tuple(m.lstm.weight_ih_l0.shape) == (4 * 192, 216)
    assert (240, 192) in shapes and (17, 240) in shapes
    assert (256, 192) in shapes and (602, 256) in shapes


def test_forward_returns_logits_prediction_and_state_of_the_right_shapes():
    cfg = ModelConfig(
        input_dim=10, n_classes=5, encoder=(8,), hidden=6, classifier=(7,), predictor=(4,)
    )
    m = ContactLSTM(cfg)
    out = m(torch.rand(3, 11, 10))
    assert out.logits.shape == (3, 11, 5)
    assert out.pred_mean.shape == (3, 11, 10) and out.pred_scale.shape == (3, 11, 10)
    assert bool((out.pred_scale >= cfg.min_scale).all())
    assert out.state[0].shape == (1, 3, 6) and out.state[1].shape == (1, 3, 6)
    assert m(torch.rand(3, 11, 10), predict=False).pred_mean is None


def test_input_width_follows_the_config_for_modality_ablations():
    m = ContactLSTM(ModelConfig(input_dim=172))
    assert m(torch.rand(1, 2, 172)).logits.shape == (1, 2, 17)
    with pytest.raises(ShapeError, match="172"):
        m(torch.rand(1, 2, 301))


def test_model_config_rejects_bad_sizes_and_activations():
    with pytest.raises(ConfigError, match="activation"):
        ModelConfig(activation="gelu")
    with pytest.raises(ConfigError):
        ModelConfig(hidden=0)


def test_model_config_round_trips_through_its_dict():
    cfg = ModelConfig(encoder=(5, 6), activation="tanh")
    assert ModelConfig.from_dict(cfg.to_dict()) == cfg
