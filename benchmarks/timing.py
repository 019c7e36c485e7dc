"""Wall-clock timing that is right on a GPU: a GPU runs what it is given asynchronously.

Without a synchronize before each clock read, a GPU's time is the time to queue its
kernels, not to run them; `elapsed(device, run)` waits for the device before starting and
before stopping the clock. On a CPU it is a plain `time.perf_counter()` difference.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import torch


def synchronize(device: str | torch.device) -> None:
    """Waits until `device` has run everything queued on it (nothing to wait for on a CPU)."""
    device = torch.device(device)
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def elapsed(device: str | torch.device, run: Callable[..., Any], *args: Any) -> tuple[float, Any]:
    """`(seconds, value)`: how long `run(*args)` takes, its work on `device` included, and what it returned."""
    synchronize(device)
    start = time.perf_counter()
    value = run(*args)
    synchronize(device)
    return time.perf_counter() - start, value
