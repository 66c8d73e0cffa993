import math

import pytest
import torch

from smi_console.classifier.adaterm import AdaTerm
from smi_console.errors import ConfigError


def _noisy_grads(n: int, d: int, seed: int, scale: float = 1.0) -> list[torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    return [scale * (0.3 + torch.randn(d, generator=gen)) for _ in range(n)]


def _run(opt_cls, grads, **kw) -> tuple[torch.Tensor, torch.optim.Optimizer]:
    p = torch.nn.Parameter(torch.zeros(grads[0].shape))
    opt = opt_cls([p], **kw)
    for g in grads:
        p.grad = g.clone()
        opt.step()
    return p.detach().clone(), opt


def test_infinite_dof_equals_the_adam_like_rule_exactly():
    grads = _noisy_grads(50, 64, seed=1)
    lr, b1, b2, eps = 1e-3, 0.9, 0.9, 1e-5
    got, _ = _run(AdaTerm, grads, lr=lr, k_dof=math.inf)
    theta = torch.zeros(64)
    m = torch.zeros(64)
    v = torch.zeros(64)
    s = torch.full((64,), eps**2)
    for t, g in enumerate(grads, start=1):
        r = (g - m) ** 2
        m = b1 * m + (1 - b1) * g
        v = b2 * v + (1 - b2) * r
        s = b2 * s + (1 - b2) * eps**2
        theta = theta - lr * (m / (1 - b1**t)) / torch.sqrt((v + s) / (1 - b2**t))
    torch.testing.assert_close(got, theta, rtol=1e-6, atol=1e-9)


def test_a_single_huge_outlier_gradient_barely_moves_adaterm_but_moves_adam():
    d = 200
    grads = _noisy_grads(400, d, seed=2)
    outlier = grads[-1].clone()
    outlier[:] = 1e6
    moved = {}
    for name, cls, kw in (("adaterm", AdaTerm, {}), ("adam", torch.optim.Adam, {})):
        clean, _ = _run(cls, grads + [grads[0]], lr=1e-3, **kw)
        dirty, _ = _run(cls, grads + [outlier], lr=1e-3, **kw)
        moved[name] = float((dirty - clean).abs().max())
    # AdaTerm nearly skips the outlier: it deviates from the clean run by less than a
    # third of one lr-sized step; Adam jumps several lr along the outlier.
    assert moved["adaterm"] < 3e-4
    assert moved["adam"] > 1.5e-3
    assert moved["adam"] > 10 * moved["adaterm"]


def test_warm_up_keeps_the_first_steps_tiny_and_then_reaches_lr_sized_steps():
    d = 1000
    grads = _noisy_grads(300, d, seed=3)
    p = torch.nn.Parameter(torch.zeros(d))
    opt = AdaTerm([p], lr=1e-3)
    steps = []
    for g in grads:
        before = p.detach().clone()
        p.grad = g.clone()
        opt.step()
        steps.append(float((p.detach() - before).abs().mean()))
    assert steps[0] < 1e-6  # D ≫ 1 on the first step: τ ≈ 0
    assert max(steps[:5]) < 1e-4
    assert sum(steps[-50:]) / 50 > 2e-4  # steady state: steps of the order of lr


def test_dof_moves_slowly_from_its_initial_value_under_gaussian_noise():
    grads = _noisy_grads(1000, 1000, seed=4)
    _, opt = _run(AdaTerm, grads, lr=1e-3)
    state = next(iter(opt.state.values()))
    nu = float(state["dof"])
    assert 1.0 < nu < 1.05


def test_frozen_dof_stays_at_its_initial_value():
    grads = _noisy_grads(100, 100, seed=5)
    _, opt = _run(AdaTerm, grads, beta_dof=1.0, ini_dof=5.0)
    nu = float(next(iter(opt.state.values()))["dof"])
    assert nu == pytest.approx(5.0)


def test_adaterm_minimises_a_noisy_quadratic():
    gen = torch.Generator().manual_seed(6)
    target = torch.randn(50, generator=gen)
    p = torch.nn.Parameter(torch.zeros(50))
    opt = AdaTerm([p], lr=1e-2, amsgrad=True, adabias_corr=True)
    for _ in range(1500):
        opt.zero_grad()
        loss = ((p - target) ** 2).sum()
        loss.backward()
        p.grad += 0.1 * torch.randn(50, generator=gen)
        opt.step()
    assert float((p.detach() - target).abs().max()) < 0.1


def test_adaterm_rejects_invalid_settings_with_the_valid_range():
    p = torch.nn.Parameter(torch.zeros(3))
    with pytest.raises(ConfigError, match="betas"):
        AdaTerm([p], betas=(0.9, 1.0))
    with pytest.raises(ConfigError, match="lr"):
        AdaTerm([p], lr=0.0)
