"""Adam with a lean step: one fused kernel call, none of the Optimizer wrapper's bookkeeping.

An update of these small networks is short enough that `torch.optim.Adam.step()`'s
Python work (hooks, grouping tensors by device and dtype, option checks) is a visible
share of it. `LeanAdam` keeps `torch.optim.Adam`'s state, `state_dict` and
`load_state_dict` and its arithmetic (the fused kernel, `fused=True`), and calls that
kernel directly once each parameter has state.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch

_FUSED_DEVICES = ("cpu", "cuda")


class LeanAdam(torch.optim.Adam):
    """`torch.optim.Adam(fused=True)` without the per-step wrapper cost.

    Supports one parameter group without AMSGrad, weight decay or `maximize` (what the
    learners use); the first step, which creates the state, goes through Adam itself.
    Optimizer step hooks are not run.
    """

    def __init__(self, params: Iterable[torch.Tensor], lr: float, device: torch.device):
        super().__init__(params, lr=lr, fused=device.type in _FUSED_DEVICES)
        if len(self.param_groups) != 1:
            raise ValueError("LeanAdam takes one parameter group.")
        self._params = list(self.param_groups[0]["params"])

    def __setstate__(self, state):
        # Optimizer's copy/pickle state holds param_groups, not our list: rebuild it.
        super().__setstate__(state)
        self._params = list(self.param_groups[0]["params"])

    def zero_grad(self, set_to_none: bool = True) -> None:
        if not set_to_none:
            raise ValueError("LeanAdam only drops gradients (set_to_none=True).")
        for p in self._params:
            p.grad = None

    @torch.no_grad()
    def step(self, closure=None):  # noqa: D102 (torch.optim.Adam.step)
        group = self.param_groups[0]
        if closure is not None or not group["fused"] or len(self.state) < len(self._params):
            return super().step(closure)
        params = [p for p in self._params if p.grad is not None]
        if not params:
            return None
        states = [self.state[p] for p in params]
        steps = [s["step"] for s in states]
        torch._foreach_add_(steps, 1)
        beta1, beta2 = group["betas"]
        torch._fused_adam_(
            params,
            [p.grad for p in params],
            [s["exp_avg"] for s in states],
            [s["exp_avg_sq"] for s in states],
            [],
            steps,
            amsgrad=False,
            lr=group["lr"],
            beta1=beta1,
            beta2=beta2,
            weight_decay=0.0,
            eps=group["eps"],
            maximize=False,
        )
        return None


# torch.optim.Optimizer wraps each subclass's `step` in its hook and profiler machinery
# unless the function is marked as already wrapped. That wrapper costs about as much as
# the kernel here; LeanAdam.step runs no optimizer hooks.
LeanAdam.step.hooked = True
