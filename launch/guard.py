"""The finiteness guard: a run stops at the first non-finite loss or weight, before it is saved.

The learner's metrics (losses, entropy, Q) are checked after every update (a few
scalar ops); every learned tensor before each checkpoint (one fused norm). A
non-finite value stops the run with the step and the quantity named, and the bad
state is never written: `latest` stays the last checkpoint that passed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import torch

DIVERGING = 1e10  # A finite loss this large is reported once: the run is diverging.


class NonFiniteError(RuntimeError):
    """A loss or weight became NaN or infinite."""


class FinitenessGuard:
    """Checks a learner's metrics and tensors; warns once on a loss past `DIVERGING`."""

    def __init__(self, tensors: Callable[[], list[torch.Tensor]], warn: Callable[[str], None] = print):
        self._tensors = tensors
        self._warn = warn
        self._warned = False
        self._seen: Mapping | None = None

    def check_metrics(self, metrics: Mapping[str, torch.Tensor], step: int) -> None:
        """Raises `NonFiniteError` if a metric of the latest update is not finite."""
        if not metrics or metrics is self._seen:
            return  # No update since the last check.
        self._seen = metrics
        raw = list(metrics.values())
        if all(isinstance(v, torch.Tensor) and v.dim() == 0 for v in raw):
            values = torch.stack(raw).float()
        else:
            values = torch.tensor([float(v) for v in raw])
        largest = values.abs().max().item()  # NaN propagates through max: one read checks all.
        if not math.isfinite(largest):
            name, value = next((k, v) for k, v in zip(metrics, values.tolist()) if not math.isfinite(v))
            raise NonFiniteError(
                f"{name} became {value} at step {step}: training stopped, no checkpoint of this state was "
                "written (lower the learning rates, or check the rewards)."
            )
        if largest > DIVERGING and not self._warned:
            self._warned = True
            name = list(metrics)[int(values.abs().argmax())]
            self._warn(f"warning: {name} is {largest:.3g} at step {step}: the run is diverging.")

    def check_tensors(self, step: int) -> None:
        """Raises `NonFiniteError` if a learned tensor holds a NaN or infinity."""
        tensors = self._tensors()
        if not tensors:
            return
        norms = torch._foreach_norm([t.detach() for t in tensors])
        if bool(torch.stack(norms).isfinite().all()):
            return
        if all(bool(t.isfinite().all()) for t in tensors):
            return  # A norm overflowed on large but finite weights.
        raise NonFiniteError(
            f"the learner's weights hold NaN or infinite values at step {step}: training stopped, no checkpoint "
            "of this state was written (lower the learning rates)."
        )
