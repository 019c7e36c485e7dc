"""The update's matmul precision: float32, or bfloat16 autocast with float32 everything else.

Under "bfloat16" the networks' matmuls run in bfloat16 (oneDNN runs them with AMX or
AVX-512 where a CPU has them; a CPU without is refused, not run float32 under the label),
while the master weights, optimizer state, targets, losses, distributions and replay stay
float32: each network casts its output back to float32 (`agents/networks.py`). Acting
stays float32: a one-row matmul is overhead-bound.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

PRECISIONS = ("float32", "bfloat16")  # What a run trains in, as its saved config records it.
CHOICES = (*PRECISIONS, "auto")  # What a config may ask for: "auto" is bfloat16 where supported, else float32.
DEFAULT = "float32"  # An unset `precision` on a new run (a resumed run keeps its own).
# torch is imported where used: launch.training.resolve reads these without importing torch.


class PrecisionError(ValueError):
    """bfloat16 asked for where the device has no bfloat16 matmuls; the message names the fix."""


def bfloat16_supported(device: torch.device) -> bool:
    """Whether `device` has fast bfloat16 matmuls."""
    import torch

    if device.type == "cuda":  # Native bfloat16 (Ampere and later) on the run's own GPU, not emulated.
        index = device.index if device.index is not None else torch.cuda.current_device()
        return torch.cuda.get_device_properties(index).major >= 8
    return device.type == "cpu" and bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def choose(requested: str, supported: bool, device_type: str = "cpu") -> str:
    """The precision a run trains in when it asks for `requested` on a device that has (`supported`)
    bfloat16 matmuls or not: "auto" picks; "bfloat16" where it is not supported is refused, never
    run as float32 under a bfloat16 label (a results table would then mix the two unseen).

    Raises:
      PrecisionError: bfloat16 asked for where it is not supported.
      ValueError: `requested` is none of `CHOICES`.
    """
    if requested not in CHOICES:
        raise ValueError(f"precision must be one of {CHOICES}, got {requested!r}.")
    if requested == "auto":
        return "bfloat16" if supported else "float32"
    if requested == "bfloat16" and not supported:
        why = (
            "it is older than Ampere (compute capability 8.0), so they would be emulated"
            if device_type == "cuda"
            else "oneDNN has no AVX-512 or AMX bfloat16 path here; emulated they are many times slower than float32"
        )
        raise PrecisionError(
            f"precision='bfloat16' but this {device_type} has no bfloat16 matmuls ({why}): use "
            "--config.precision=float32, or auto to take bfloat16 where a machine has it."
        )
    return requested


def resolve(requested: str, device: torch.device) -> str:
    """`choose` for `device`, asking it whether it has bfloat16 matmuls only when that decides."""
    if requested not in ("bfloat16", "auto"):
        return choose(requested, False, device.type)
    return choose(requested, bfloat16_supported(device), device.type)


def autocast(device: torch.device, precision: str) -> Callable[[], AbstractContextManager]:
    """A context factory for the update's forward passes at `precision` ("float32" or "bfloat16").

    Raises:
      PrecisionError: "bfloat16" on a device without bfloat16 matmuls (see `choose`).
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}.")
    if precision == "float32":
        return contextlib.nullcontext
    resolve(precision, device)
    import torch

    return functools.partial(torch.autocast, device.type, dtype=torch.bfloat16)
