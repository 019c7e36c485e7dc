"""The fused ensemble MLP (`agents/ensemble_mlp.py`) is the autograd network it replaces.

Checked against `EnsembleMLP.reference_forward` (plain `baddbmm` and `relu` under
autograd): outputs and every gradient, in float32 and under bfloat16 autocast, for
each combination of what needs a gradient; in float64 by `gradcheck`; and whole
learners, fused against reference, over a few hundred updates per agent.
"""

import pytest
import torch

from agents.ensemble_mlp import EnsembleMLPFunction
from agents.networks import EnsembleMLP
from tests.test_seed_axis import LEARNERS, _batch, _learner


def _net(out: int) -> EnsembleMLP:
    torch.manual_seed(0)
    net = EnsembleMLP(4, [7, 32, 32, out])
    with torch.no_grad():
        for b in net.biases:
            b.normal_()  # Nonzero biases: their gradient is checked too.
    return net


def _grads(net, forward, x, dtype):
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=dtype == torch.bfloat16):
        y = forward(x)
    wanted = [t for t in (x, *net.parameters()) if t.requires_grad]
    if not wanted:
        return y, []
    return y, torch.autograd.grad((y * torch.linspace(-1, 1, y.numel()).view_as(y)).sum(), wanted)


@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
@pytest.mark.parametrize("out", [1, 6])
@pytest.mark.parametrize("x_grad, param_grad", [(True, True), (True, False), (False, True), (False, False)])
def test_fused_forward_and_gradients_are_autograds(dtype, out, x_grad, param_grad):
    net = _net(out).requires_grad_(param_grad)
    x = torch.randn(4, 9, 7, requires_grad=x_grad)
    y, grads = _grads(net, net, x, dtype)
    y_ref, grads_ref = _grads(net, net.reference_forward, x, dtype)
    assert y.dtype == torch.float32  # The weights' precision, whatever the autocast.
    torch.testing.assert_close(y, y_ref, rtol=0, atol=0)
    assert len(grads) == len(grads_ref) == x_grad + 6 * param_grad
    for g, g_ref in zip(grads, grads_ref):
        assert g.dtype == torch.float32
        # The same matmuls in the same precision; the bias sums may reduce in another order.
        torch.testing.assert_close(g, g_ref, rtol=1e-6 if dtype == torch.float32 else 1e-2, atol=1e-6)


def test_fused_gradcheck_float64():
    net = _net(3).double()
    x = torch.randn(4, 5, 7, dtype=torch.float64, requires_grad=True)
    params = tuple(p for layer in zip(net.weights, net.biases) for p in layer)  # w0, b0, w1, b1, ...
    # Finite differences against the node's backward, for the input and every parameter.
    assert torch.autograd.gradcheck(lambda x, *ps: EnsembleMLPFunction.apply(x, ps, *ps), (x, *params))


@pytest.mark.parametrize("name", sorted(LEARNERS))
@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_fused_learner_trains_as_the_autograd_one(name, precision):
    """300 updates of a 2-seed group, fused against reference networks, from the same weights and batches."""
    fused, reference = _learner(name, (0, 1), precision), _learner(name, (0, 1), precision)
    for net in (reference.policy, reference.critic, reference.target_critic, getattr(reference, "target_policy", None)):
        if net is not None:
            net.net.fused = False
    for step in range(300):
        batch = _batch(2, seed=step)
        m_fused, m_ref = fused.update(batch), reference.update(batch)
        for key in ("critic_loss", "actor_loss"):
            if key in m_ref:
                # float32: equal to rounding (the bias sums' order); bfloat16 as well, its matmuls being the same.
                torch.testing.assert_close(m_fused[key], m_ref[key], rtol=1e-4, atol=1e-5, msg=f"{key} at {step}")
    for p, q in zip(fused.tensors(), reference.tensors()):
        torch.testing.assert_close(p, q, rtol=1e-4, atol=1e-5)
