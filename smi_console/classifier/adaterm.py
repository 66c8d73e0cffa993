"""AdaTerm (Ilboudo, Kobayashi, Matsubara, Neurocomputing 2023) as a torch optimizer.

Implemented from the update rule in ``docs/classifier.md`` (the current rule of the
authors' reference, May 2023): moments estimated under a Student-t model of the
gradient, so an outlying gradient (large Mahalanobis-like distance ``D``) shrinks its
own weight ``τ`` and barely moves the parameters. ``k_dof = inf`` reduces it to an
AdaBelief-like rule with ``s`` as the floor of the denominator.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import torch
from torch.optim import Optimizer

from smi_console.errors import ConfigError

_TINY = float(torch.finfo(torch.float32).tiny)
_W_MAX = -math.log(_TINY)  # ≈ 87.3


class AdaTerm(Optimizer):
    """Adaptive t-distribution estimated robust moments.

    Args:
        params: parameters or parameter groups.
        lr: step size (the paper trains with 5e-4).
        betas: ``(β1, β2)`` nominal smoothing of the first and second moments.
        eps: ``ε``; ``ε²`` is the floor and the initial value of ``s``.
        weight_decay: coupled L2 coefficient (``g ← g + λθ``).
        amsgrad: ``False`` off; ``True`` keeps the running maximum of the denominator;
            a float ``a`` in (0, 1] keeps a decaying maximum ``max(a·u_max, u)``.
        ini_dof: initial degrees of freedom ``ν₀ = max(k_dof + ε, ini_dof)``.
        uncentered: use ``v + m²`` instead of ``v`` in the denominator.
        adabias_corr: bias-correct with the accumulated adaptive rates, not ``βᵗ``.
        k_dof: lower bound of ``ν``; ``math.inf`` gives the Adam/AdaBelief-like rule.
        beta_dof: smoothing of ``ν``; 1.0 freezes it.
    """

    def __init__(
        self,
        params: Iterable[torch.Tensor] | Iterable[dict[str, Any]],
        lr: float = 1e-3,
        *,
        betas: tuple[float, float] = (0.9, 0.9),
        eps: float = 1e-5,
        weight_decay: float = 0.0,
        amsgrad: bool | float = False,
        ini_dof: float = 0.0,
        uncentered: bool = False,
        adabias_corr: bool = False,
        k_dof: float = 1.0,
        beta_dof: float = 0.9,
    ) -> None:
        if not lr > 0:
            raise ConfigError(f"lr must be > 0, got {lr}")
        if not all(0.0 <= b < 1.0 for b in betas):
            raise ConfigError(f"betas must lie in [0, 1), got {betas}")
        if not eps > 0:
            raise ConfigError(f"eps must be > 0, got {eps}")
        if not k_dof > 0:
            raise ConfigError(f"k_dof must be > 0 (math.inf allowed), got {k_dof}")
        if not 0.0 <= beta_dof <= 1.0:
            raise ConfigError(f"beta_dof must lie in [0, 1], got {beta_dof}")
        if not isinstance(amsgrad, bool) and not 0.0 < float(amsgrad) <= 1.0:
            raise ConfigError(f"amsgrad must be a bool or a decay in (0, 1], got {amsgrad}")
        defaults = dict(
            lr=lr,
            betas=tuple(betas),
            eps=eps,
            weight_decay=weight_decay,
            amsgrad=amsgrad,
            ini_dof=ini_dof,
            uncentered=uncentered,
            adabias_corr=adabias_corr,
            k_dof=k_dof,
            beta_dof=beta_dof,
        )
        super().__init__(params, defaults)

    def _init_state(self, p: torch.Tensor, group: dict[str, Any]) -> dict[str, Any]:
        eps2 = group["eps"] ** 2
        k = group["k_dof"]
        state = self.state[p]
        state["step"] = 0
        state["m"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        state["v"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        state["s"] = torch.full_like(p, eps2, memory_format=torch.preserve_format)
        if math.isfinite(k):
            nu0 = max(k + group["eps"], group["ini_dof"])
            state["dof"] = torch.tensor(nu0, dtype=torch.float32, device=p.device)
        if group["adabias_corr"]:
            state["c1"] = torch.zeros((), dtype=p.dtype, device=p.device)
            state["c2"] = torch.zeros((), dtype=p.dtype, device=p.device)
        if group["amsgrad"] is not False:
            state["u_max"] = torch.zeros_like(p, memory_format=torch.preserve_format)
        return state

    @torch.no_grad()
    def step(self, closure: Callable[[], torch.Tensor] | None = None) -> torch.Tensor | None:
        """Perform one update; ``closure`` re-evaluates the loss if given."""
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        for group in self.param_groups:
            for p in group["params"]:
                if p.grad is None:
                    continue
                if p.grad.is_sparse:
                    raise ConfigError("AdaTerm does not support sparse gradients")
                state = self.state[p] if self.state[p] else self._init_state(p, group)
                self._update(p, p.grad, state, group)
        return loss

    @staticmethod
    def _update(
        p: torch.Tensor, grad: torch.Tensor, state: dict[str, Any], group: dict[str, Any]
    ) -> None:
        beta1, beta2 = group["betas"]
        eps = group["eps"]
        eps2 = eps * eps
        k = group["k_dof"]
        g = grad if group["weight_decay"] == 0 else grad.add(p, alpha=group["weight_decay"])
        m, v, s = state["m"], state["v"], state["s"]

        r = (g - m).square_()
        if math.isfinite(k):
            nu = state["dof"]
            var = v + s
            dist = (r / var).mean().to(nu.dtype)  # D: a per-tensor scalar, kept on device
            w = (nu + 1.0) / (nu + dist)
            tau = w * nu / (nu + 1.0)
            tau1 = (tau * (1.0 - beta1)).to(p.dtype)
            tau2 = (tau * (1.0 - beta2)).to(p.dtype)
            delta = (r - dist.to(p.dtype) * var).div_(nu.to(p.dtype)).clamp_(min=eps2)
            if group["beta_dof"] < 1.0:
                wc = w.clamp(min=_TINY)
                wt = wc - torch.log(wc)
                tau_nu = wt / _W_MAX * (1.0 - group["beta_dof"])
                target = ((nu + 2.0) / (nu + 1.0) + nu) / wt * (1.0 - k / nu) + k + eps
                nu.mul_(1.0 - tau_nu).add_(tau_nu * target)
            m.add_((g - m).mul_(tau1))
            v.mul_(1.0 - tau2).add_(r.mul_(tau2))
            s.mul_(1.0 - tau2).add_(delta.mul_(tau2))
        else:
            tau1 = torch.tensor(1.0 - beta1, dtype=p.dtype, device=p.device)
            tau2 = torch.tensor(1.0 - beta2, dtype=p.dtype, device=p.device)
            m.add_((g - m).mul_(tau1))
            v.mul_(1.0 - tau2).add_(r.mul_(tau2))
            s.mul_(1.0 - tau2).add_(tau2 * eps2)

        state["step"] += 1
        t = state["step"]
        if group["adabias_corr"]:
            state["c1"].mul_(1.0 - tau1).add_(tau1)
            state["c2"].mul_(1.0 - tau2).add_(tau2)
            b1, b2 = state["c1"], state["c2"]
        else:
            b1, b2 = 1.0 - beta1**t, 1.0 - beta2**t

        u = v + m.square() if group["uncentered"] else v
        if group["amsgrad"] is not False:
            decay = 1.0 if group["amsgrad"] is True else float(group["amsgrad"])
            u_max = state["u_max"]
            torch.maximum(u_max.mul_(decay), u, out=u_max)
            u = u_max
        denom = ((u + s) / b2).sqrt_()
        p.addcdiv_(m / b1, denom, value=-group["lr"])
