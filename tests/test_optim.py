"""LeanAdam computes what torch.optim.Adam computes, across a checkpoint round trip."""

import copy

import pytest
import torch

from agents.optim import LeanAdam


def _steps(opt, params, grads):
    for g in grads:
        opt.zero_grad(set_to_none=True)
        for p, gp in zip(params, g):
            p.grad = gp.clone()
        opt.step()


def test_lean_adam_matches_torch_adam_and_resumes_from_its_state_dict():
    torch.manual_seed(0)
    init = [torch.randn(5, 3), torch.randn(3)]
    grads = [[torch.randn(5, 3), torch.randn(3)] for _ in range(6)]
    ref = [p.clone().requires_grad_() for p in init]
    ref_opt = torch.optim.Adam(ref, lr=1e-2)
    _steps(ref_opt, ref, grads)

    lean = [p.clone().requires_grad_() for p in init]
    lean_opt = LeanAdam(lean, 1e-2, torch.device("cpu"))
    _steps(lean_opt, lean, grads[:3])
    resumed = [p.detach().clone().requires_grad_() for p in lean]
    resumed_opt = LeanAdam(resumed, 1e-2, torch.device("cpu"))
    resumed_opt.load_state_dict(lean_opt.state_dict())
    _steps(resumed_opt, resumed, grads[3:])

    for r, p in zip(ref, resumed):
        torch.testing.assert_close(p, r, rtol=1e-6, atol=1e-7)
    assert int(resumed_opt.state[resumed[0]]["step"]) == 6


def test_lean_adam_leaves_parameters_without_gradients_alone():
    a, b = torch.ones(2, requires_grad=True), torch.ones(2, requires_grad=True)
    opt = LeanAdam([a, b], 0.1, torch.device("cpu"))
    _steps(opt, [a, b], [[torch.ones(2), torch.ones(2)]])
    opt.zero_grad()
    a.grad = torch.ones(2)
    before = b.detach().clone()
    opt.step()
    assert torch.equal(b.detach(), before) and int(opt.state[b]["step"]) == 1


def test_lean_adam_refuses_what_it_does_not_implement():
    with pytest.raises(ValueError, match="set_to_none"):
        LeanAdam([torch.ones(1, requires_grad=True)], 0.1, torch.device("cpu")).zero_grad(set_to_none=False)


def test_a_deep_copy_steps_its_own_parameters():
    a = torch.ones(2, requires_grad=True)
    opt = LeanAdam([a], 0.1, torch.device("cpu"))
    _steps(opt, [a], [[torch.ones(2)]] * 2)
    twin_a, twin_opt = copy.deepcopy((a, opt))
    _steps(twin_opt, [twin_a], [[torch.ones(2)]])
    assert torch.equal(a.detach(), torch.full((2,), a[0].item())) and not torch.equal(twin_a, a)
    assert int(twin_opt.state[twin_a]["step"]) == 3 and int(opt.state[a]["step"]) == 2


@pytest.mark.slow  # A fresh process that trains: over SLOW_SECONDS here.
def test_an_eager_run_never_imports_dynamo(tmp_path):
    """Optimizer's bookkeeping imports torch._dynamo at its first call (seconds of a process's start on a slow
    CPU); a LeanAdam's life and an eager run and its resume never call it wrapped, so they never pay for it."""
    import subprocess
    import sys

    from tests.cli import ROOT

    script = f"""
import sys
import torch
from agents.optim import LeanAdam
a = torch.ones(2, requires_grad=True)
opt = LeanAdam([a], 0.1, torch.device("cpu"))
a.grad = torch.ones(2)
opt.step()
LeanAdam([a], 0.1, torch.device("cpu")).load_state_dict(opt.state_dict())
from configs import smoke
from launch.training.train import train
for steps in (130, 160):  # A run, then its resume from the checkpoint at 130.
    config = smoke.get_config()
    config.update(num_steps=steps, eval_every=130, checkpoint_every=130, progress=False, workdir={str(tmp_path)!r})
    train(config)
assert "torch._dynamo" not in sys.modules, "torch._dynamo was imported"
"""
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Resumed" in done.stdout, done.stdout
