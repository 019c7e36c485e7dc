"""The finiteness guard: a run stops at the first non-finite loss or weight, before it is saved.

The learner's metrics (losses, entropy, Q) are checked after every update (a few
scalar ops); every learned tensor before each checkpoint (one fused norm). A
non-finite value stops the run with the step and the quantity named, and the bad
state is never written: `latest` stays the last checkpoint that passed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import torch

DIVERGING = 1e10  # A finite loss this large is reported once: the run is diverging.


class NonFiniteError(RuntimeError):
    """A loss or weight became NaN or infinite."""


class FinitenessGuard:
    """Checks a learner's metrics and tensors; warns once on a loss past `DIVERGING`."""

    def __init__(
        self,
        tensors: Callable[[], list[torch.Tensor]],
        warn: Callable[[str], None] = print,
        seeds: Sequence[int] = (0,),
    ):
        self._tensors = tensors
        self._seeds = list(seeds)  # The group's: metrics are [K], seed seeds[k] at index k.
        self._warn = warn
        self._warned = False
        self._seen: Mapping | None = None

    def check_metrics(self, metrics: Mapping[str, torch.Tensor], step: int) -> None:
        """Raises `NonFiniteError` if a metric of the latest update is not finite (for any seed of the group)."""
        if not metrics or metrics is self._seen:
            return  # No update since the last check.
        self._seen = metrics
        # Each [K] (or a number); on the device of the first tensor, so CUDA metrics, CPU tensors and
        # numbers mix (one copy per CPU metric on a GPU run, no sync but the one read below).
        device = next((v.device for v in metrics.values() if isinstance(v, torch.Tensor)), torch.device("cpu"))
        raw = [torch.as_tensor(v, device=device).detach().reshape(-1) for v in metrics.values()]
        values = torch.cat([v.float() for v in raw])
        largest = values.abs().max().item()  # NaN propagates through max: one read checks all.
        if math.isfinite(largest) and largest <= DIVERGING:
            return
        names = [name for name, v in zip(metrics, raw) for _ in range(v.numel())]
        seeds = [k for v in raw for k in range(v.numel())]
        of_seed = lambda i: f" of seed {self._seeds[seeds[i]]}" if len(self._seeds) > 1 else ""  # noqa: E731
        if not math.isfinite(largest):
            i = next(i for i, v in enumerate(values.tolist()) if not math.isfinite(v))
            raise NonFiniteError(
                f"{names[i]}{of_seed(i)} became {values[i].item()} at step {step}: training stopped, no checkpoint "
                "of this state was written (lower the learning rates, or check the rewards)."
            )
        if not self._warned:
            self._warned = True
            i = int(values.abs().argmax())
            self._warn(f"warning: {names[i]}{of_seed(i)} is {largest:.3g} at step {step}: the run is diverging.")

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
