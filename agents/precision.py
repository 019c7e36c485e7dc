"""The update's matmul precision: float32, or bfloat16 autocast with float32 everything else.

Under "bfloat16" the networks' matmuls run in bfloat16 (on this kind of CPU, oneDNN uses
AMX or AVX-512 BF16 for them), while the master weights, optimizer state, targets,
losses, distributions and replay stay float32: each network casts its output back to
float32 (`agents/networks.py`). Acting stays float32: a one-row matmul is overhead-bound.
"""

from __future__ import annotations

import contextlib
import functools
import sys
from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

PRECISIONS = ("float32", "bfloat16")
_told: set[str] = set()  # Devices already told they lack bfloat16.
# torch is imported where used: launch.training.resolve reads PRECISIONS without importing torch.


def bfloat16_supported(device: torch.device) -> bool:
    """Whether `device` has fast bfloat16 matmuls."""
    import torch

    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    return device.type == "cpu" and bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def autocast(device: torch.device, precision: str) -> Callable[[], AbstractContextManager]:
    """A context factory for the update's forward passes at `precision`.

    Where bfloat16 is asked for and `device` lacks it, says so once and runs float32.
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}.")
    if precision == "float32":
        return contextlib.nullcontext
    if not bfloat16_supported(device):
        if device.type not in _told:
            _told.add(device.type)
            print(f"warning: this {device.type} has no fast bfloat16 matmuls; training runs float32.", file=sys.stderr)
        return contextlib.nullcontext
    import torch

    return functools.partial(torch.autocast, device.type, dtype=torch.bfloat16)
