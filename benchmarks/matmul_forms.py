"""Which form of the ensemble's matmuls runs fastest here, per shape and precision (forward and backward).

    python benchmarks/matmul_forms.py [--threads 1] [--members 2 10]

A hidden layer of the critics (E = 2K members, batch 256, 256 -> 256 units) as:
`bmm` with weights `[E, in, out]` (ours), `bmm` with `[E, out, in]` transposed, a loop of
`mm` per member, and the backward's two products with their transposed operands as
views or copied contiguous. Then the one-unit output layer: a `bmm` against a dot
product (multiply and sum), forward and both backward products. Best of 7 repeats of
30 calls each, in microseconds and GFLOP/s; float32 and bfloat16.
"""

from __future__ import annotations

import argparse
import time

import torch


def best_us(fn, calls: int = 30, repeats: int = 7) -> float:
    """The best of `repeats` timings of `calls` calls, per call, in microseconds."""
    for _ in range(5):
        fn()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def hidden_layer(e: int, dtype: torch.dtype, m: int = 256, h: int = 256) -> None:
    x, g = torch.randn(e, m, h, dtype=dtype), torch.randn(e, m, h, dtype=dtype)
    w_io, w_oi = torch.randn(e, h, h, dtype=dtype), torch.randn(e, h, h, dtype=dtype)
    xs, ws = list(x), list(w_io)
    flops = 2 * e * m * h * h
    forms = {
        "forward bmm, weights [E, in, out]": (lambda: torch.bmm(x, w_io), 1),
        "forward bmm, weights [E, out, in].mT": (lambda: torch.bmm(x, w_oi.mT), 1),
        "forward loop of mm per member": (lambda: [torch.mm(a, b) for a, b in zip(xs, ws)], 1),
        "backward bmm, transposed views": (lambda: (torch.bmm(g, w_io.mT), torch.bmm(x.mT, g)), 2),
        "backward bmm, transposed copies": (
            lambda: (torch.bmm(g, w_io.mT.contiguous()), torch.bmm(x.mT.contiguous(), g)),
            2,
        ),
    }
    for name, (fn, products) in forms.items():
        us = best_us(fn)
        print(f"{str(dtype)[6:]:9} E={e:<3} {name:40} {us:8.0f} us {products * flops / us / 1e3:6.0f} GFLOP/s")


def output_layer(e: int, dtype: torch.dtype, m: int = 256, h: int = 256) -> None:
    a = torch.relu(torch.randn(e, m, h, dtype=dtype))
    w, b, g = torch.randn(e, h, 1, dtype=dtype), torch.randn(e, 1, 1, dtype=dtype), torch.randn(e, m, 1, dtype=dtype)
    forms = {
        "one-unit forward: baddbmm": lambda: torch.baddbmm(b, a, w),
        "one-unit forward: dot product": lambda: (a * w.mT).sum(-1, keepdim=True) + b,
        "weight gradient: bmm": lambda: torch.bmm(a.mT, g),
        "weight gradient: multiply and sum": lambda: (a * g).sum(1),
        "input gradient: bmm": lambda: torch.bmm(g, w.mT),
        "input gradient: broadcast multiply": lambda: g * w.mT,
    }
    for name, fn in forms.items():
        print(f"{str(dtype)[6:]:9} E={e:<3} {name:40} {best_us(fn):8.0f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--members", type=int, nargs="+", default=[2, 10], help="E: 2 critics x K seeds")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} threads")
    for dtype in (torch.float32, torch.bfloat16):
        for e in args.members:
            hidden_layer(e, dtype)
    for dtype in (torch.float32, torch.bfloat16):
        for e in args.members:
            output_layer(e, dtype)


if __name__ == "__main__":
    main()
