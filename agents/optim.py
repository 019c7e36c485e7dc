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

# "meta" runs the GPU's path in the device-placement test (`tests/test_device_placement.py`).
_FUSED_DEVICES = ("cpu", "cuda", "meta")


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
        for p in self._params:  # Adam's state, made now rather than at the first step: a compiled step cannot make it.
            self.state[p] = {
                "step": torch.zeros((), dtype=torch.float32, device=p.device),
                "exp_avg": torch.zeros_like(p, memory_format=torch.preserve_format),
                "exp_avg_sq": torch.zeros_like(p, memory_format=torch.preserve_format),
            }

    # Optimizer's bookkeeping (`add_param_group`, which `__init__` calls, `state_dict`, `load_state_dict`) is
    # wrapped so that dynamo never traces it, and the wrapper imports torch._dynamo at its first call: seconds
    # of CPU at the start of every eager run, render and test process (tests/test_optim.py). Nothing
    # calls these inside a compiled update (which calls `step` and `zero_grad`, LeanAdam's own), so they run
    # unwrapped here.
    def add_param_group(self, param_group: dict) -> None:  # noqa: D102 (torch.optim.Optimizer's)
        _unwrapped(torch.optim.Optimizer.add_param_group)(self, param_group)

    def state_dict(self) -> dict:  # noqa: D102 (torch.optim.Optimizer's)
        return _unwrapped(torch.optim.Optimizer.state_dict)(self)

    def load_state_dict(self, state_dict: dict) -> None:  # noqa: D102 (torch.optim.Optimizer's)
        _unwrapped(torch.optim.Optimizer.load_state_dict)(self, state_dict)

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
        beta1, beta2 = group["betas"]
        if torch.compiler.is_compiling():
            # Inside a compiled update the fused kernel cannot be traced: the same arithmetic, written out.
            _adam_arithmetic(params, states, lr=group["lr"], beta1=beta1, beta2=beta2, eps=group["eps"])
            return None
        torch._foreach_add_(steps, 1)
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


def _unwrapped(method):
    """`method` without torch's `_disable_dynamo` wrapper (functools.wraps keeps the original as `__wrapped__`)."""
    return getattr(method, "__wrapped__", method)


def _adam_arithmetic(params, states, *, lr: float, beta1: float, beta2: float, eps: float) -> None:
    """Adam's step (`torch.optim.Adam`'s, without weight decay or AMSGrad), elementwise, for a compiler to fuse."""
    for p, s in zip(params, states):
        step = s["step"]
        step.add_(1)
        grad, exp_avg, exp_avg_sq = p.grad, s["exp_avg"], s["exp_avg_sq"]
        exp_avg.lerp_(grad, 1 - beta1)
        exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
        bias_correction1 = 1 - beta1**step
        bias_correction2_sqrt = (1 - beta2**step).sqrt()
        denom = exp_avg_sq.sqrt() / bias_correction2_sqrt + eps
        p.sub_(lr * exp_avg / (bias_correction1 * denom))


# torch.optim.Optimizer wraps each subclass's `step` in its hook and profiler machinery
# unless the function is marked as already wrapped. That wrapper costs about as much as
# the kernel here; LeanAdam.step runs no optimizer hooks.
LeanAdam.step.hooked = True
