"""The ensemble MLP's forward and backward as one autograd node, in float32 or bfloat16.

Why not autograd over `baddbmm` and `relu`: at these sizes (256 units, batch 256, K x 2
critics) the update is bound by passes over memory and per-op overhead more than by the
matmuls (with AMX a bfloat16 matmul here runs about 6x float32's rate). Under bfloat16
autocast, autograd records several nodes per layer (the casts of weight, bias and
input, the matmul, the ReLU) and sums each bias gradient through a float32 copy of the
whole gradient. Here the network is one node: a layer is one matmul forward and at most
two backward, each weight is cast once per call, a bias gradient is summed in place.
The arithmetic is autograd's (the same matmuls in the same precision, ReLU's gradient
masked by its output); `tests/test_ensemble_mlp.py` holds it to autograd's outputs and
gradients in float32 and under bfloat16 autocast, and whole learners to the reference.
"""

from __future__ import annotations

import torch


class EnsembleMLPFunction(torch.autograd.Function):
    """`[E, M, in] -> [E, M, out]`: ReLU hidden layers, a linear output, as one node.

    `apply(x, low, *params)`: `params` are the float32 masters `w0, b0, w1, b1, ...`
    (weights `[E, in, out]`, biases `[E, 1, out]`), which receive the gradients; `low` is
    their copies in the compute dtype (the masters themselves for float32). The output
    is in the masters' dtype.
    """

    @staticmethod
    def forward(ctx, x: torch.Tensor, low: tuple[torch.Tensor, ...], *params: torch.Tensor) -> torch.Tensor:
        dtype = low[0].dtype
        with torch.autocast(x.device.type, enabled=False):
            h = x.to(dtype)
            inputs = [h]  # Each layer's input; a hidden layer's doubles as its ReLU mask.
            *hidden, last = range(0, len(low), 2)
            for i in hidden:
                h = torch.baddbmm(low[i + 1], h, low[i]).relu_()
                inputs.append(h)
            out = torch.baddbmm(low[last + 1], h, low[last])
        ctx.save_for_backward(*inputs, *low)
        ctx.num_layers = len(inputs)
        ctx.x_dtype = x.dtype
        return out.to(params[0].dtype)

    @staticmethod
    def backward(ctx, grad_out: torch.Tensor):
        saved, n = ctx.saved_tensors, ctx.num_layers
        inputs, low = saved[:n], saved[n:]  # Each layer's input, then (w, b) per layer.
        needs = ctx.needs_input_grad  # (x, low, w0, b0, w1, b1, ...)
        master_dtype = grad_out.dtype
        grads: list[torch.Tensor | None] = [None] * len(low)
        grad_x = None
        with torch.autocast(grad_out.device.type, enabled=False):
            g = grad_out.to(low[0].dtype)
            for layer in reversed(range(n)):
                w, a = low[2 * layer], inputs[layer]
                if needs[2 + 2 * layer]:
                    grads[2 * layer] = torch.bmm(a.mT, g).to(master_dtype)
                if needs[3 + 2 * layer]:
                    grads[2 * layer + 1] = g.sum(1, keepdim=True).to(master_dtype)  # Reduced in float32 either way.
                if layer > 0:
                    # ReLU's gradient: zero where its output (this layer's input) is zero.
                    g = torch.ops.aten.threshold_backward(torch.bmm(g, w.mT), a, 0)
                elif needs[0]:
                    grad_x = torch.bmm(g, w.mT).to(ctx.x_dtype)
        return (grad_x, None, *grads)
