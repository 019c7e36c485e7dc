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


def kept(checkpoint: str | None) -> str:
    """What a stop leaves to resume from: the last checkpoint written (None: none yet)."""
    return f"the last good one, {checkpoint}, is kept" if checkpoint else "there is no earlier checkpoint to keep"


class FinitenessGuard:
    """Checks a learner's metrics and tensors; warns once on a loss past `DIVERGING`.

    On a CPU the metrics are read after every update. On a GPU a read is a wait for the
    device, so `read_every` updates are checked on the device and read at once: the first
    non-finite update (and the first diverging one) is kept there, with its step, so the
    error names the step it happened at, not the step it was read at. `check_metrics(...,
    now=True)` (a row to write) and `check_tensors` (a checkpoint to write) read at once.
    """

    def __init__(
        self,
        tensors: Callable[[], list[torch.Tensor]],
        warn: Callable[[str], None] = print,
        seeds: Sequence[int] = (0,),
        read_every: int = 1,
        saved: Callable[[], str | None] = lambda: None,
    ):
        self._tensors = tensors
        self._saved = saved  # The last checkpoint written, named by the error.
        self._seeds = list(seeds)  # The group's: metrics are [K], seed seeds[k] at index k.
        self._warn = warn
        self._warned = False
        self._seen: Mapping | None = None
        self._read_every = read_every
        self._held: _Held | None = None  # Updates checked on the device, not yet read.

    def check_metrics(self, metrics: Mapping[str, torch.Tensor], step: int, *, now: bool = False) -> None:
        """Raises `NonFiniteError` if a metric of an update so far is not finite (for any seed of the group).

        With `read_every` > 1 the latest update is checked on the device and read with the next
        `read_every - 1`, or at once with `now`.
        """
        if metrics and metrics is not self._seen:
            self._seen = metrics
            values, layout = self._flatten(metrics)
            if self._read_every == 1:
                self._report(values, layout, step)
                return
            if self._held is not None and self._held.layout != layout:
                self.read()  # Another set of metrics (an agent's alternate update): read the ones held first.
            self._held = self._held or _Held(values, layout)
            self._held.add(values, step)
        if self._held is not None and (now or self._held.count >= self._read_every):
            self.read()

    def read(self) -> None:
        """Reads the updates held on the device; raises or warns as `check_metrics` would have for each."""
        held, self._held = self._held, None
        if held is None:
            return
        read = torch.cat([held.flags.long(), held.steps]).tolist()  # The one wait for the device.
        flags, steps = read[:2], read[2:]
        for i in sorted((i for i in (0, 1) if flags[i]), key=steps.__getitem__):  # In the order they happened.
            self._report(held.values[i], held.layout, steps[i])

    @staticmethod
    def _flatten(metrics: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, tuple[tuple[str, int], ...]]:
        """Every metric in one float tensor, and its layout: each metric's name and entry count."""
        # Each [K] (or a number); on the device of the first tensor, so CUDA metrics, CPU tensors and
        # numbers mix (one copy per CPU metric on a GPU run).
        device = next((v.device for v in metrics.values() if isinstance(v, torch.Tensor)), torch.device("cpu"))
        raw = [torch.as_tensor(v, device=device).detach().reshape(-1) for v in metrics.values()]
        layout = tuple((name, v.numel()) for name, v in zip(metrics, raw))
        return torch.cat([v.float() for v in raw]), layout

    def _report(self, values: torch.Tensor, layout, step: int) -> None:
        largest = values.abs().max().item()  # NaN propagates through max: one read checks all.
        if math.isfinite(largest) and largest <= DIVERGING:
            return
        # Each entry's name and seed index, spelled out only for a value worth reporting.
        names = [name for name, n in layout for _ in range(n)]
        seeds = [k for _, n in layout for k in range(n)]
        of_seed = lambda i: f" of seed {self._seeds[seeds[i]]}" if len(self._seeds) > 1 else ""  # noqa: E731
        if not math.isfinite(largest):
            i = next(i for i, v in enumerate(values.tolist()) if not math.isfinite(v))
            raise NonFiniteError(
                f"{names[i]}{of_seed(i)} became {values[i].item()} at step {step}: training stopped without a "
                f"checkpoint of this state; {kept(self._saved())}. Lower the learning rates, or check the rewards."
            )
        if not self._warned:
            self._warned = True
            i = int(values.abs().argmax())
            self._warn(f"warning: {names[i]}{of_seed(i)} is {largest:.3g} at step {step}: the run is diverging.")

    def check_tensors(self, step: int) -> None:
        """Raises `NonFiniteError` if a metric held or a learned tensor holds a NaN or infinity."""
        self.read()
        tensors = self._tensors()
        if not tensors:
            return
        norms = torch._foreach_norm([t.detach() for t in tensors])
        if bool(torch.stack(norms).isfinite().all()):
            return
        if all(bool(t.isfinite().all()) for t in tensors):
            return  # A norm overflowed on large but finite weights.
        raise NonFiniteError(
            f"the learner's weights hold NaN or infinite values at step {step}: training stopped without a "
            f"checkpoint of this state; {kept(self._saved())}. Lower the learning rates."
        )


class _Held:
    """Updates checked on the device: the first non-finite one and the first diverging one, with their steps."""

    def __init__(self, values: torch.Tensor, layout: tuple[tuple[str, int], ...]):
        self.layout, self.count = layout, 0
        self.values = torch.zeros((2, *values.shape), dtype=values.dtype, device=values.device)
        self.steps = torch.zeros(2, dtype=torch.int64, device=values.device)
        self.flags = torch.zeros(2, dtype=torch.bool, device=values.device)  # [any non-finite, any diverging]

    def add(self, values: torch.Tensor, step: int) -> None:
        """Keeps `values` (of update `step`) where it is the first of its kind; no read of the device."""
        flags = torch.stack([~values.isfinite().all(), (values.abs() > DIVERGING).any()])
        first = flags & ~self.flags
        self.values = torch.where(first[:, None], values, self.values)
        self.steps.masked_fill_(first, step)
        self.flags |= flags
        self.count += 1
