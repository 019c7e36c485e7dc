"""What a difference's interval allows, by a margin declared before the data; how many seeds would decide it.

The rule (for `arm - baseline`, a 95% interval `[low, high]` and a margin `m > 0`):

    ahead       low > 0                       the arm is better
    behind      high < 0                      the arm is worse (even where the whole interval is within m)
    comparable  -m < low <= 0 <= high         the arm is at most m worse: non-inferior by the margin
    undecided   low <= -m and high >= 0       the data allow both "no worse" and "worse by more than m"

The margin, declared once for every table, aggregate and claim of the pages: `MARGIN` (10%) of the
size of the baseline's mean at that budget on a task's returns; over tasks, the mean of the tasks' margins,
each divided by the task's normaliser (the same as 10% of the baseline's mean normalised score where its
returns are positive; a task of negative returns, Reacher's, keeps its own margin's size). Why 10%:
it is well under the gaps between SAC implementations that the pages report (our SAC is 13-50% under
SimbaV2's v4 figures at 100k on the four Gymnasium tasks), so an arm called comparable is closer to
our SAC than SAC implementations are to each other; and a tenth of the return is about the most a
reader would still call "comparable". It is a choice, not a measurement, and is stated as one.

`seeds_to_decide` answers "how many seeds would a study of this spread need": a parametric bootstrap
(each arm's values drawn from a normal with its observed mean and standard deviation), `SIMULATIONS`
simulated studies at each seed count, each read by a normal 95% interval and the same rule; the
smallest count at which `POWER` (80%) of them reach a verdict other than undecided.
"""

from __future__ import annotations

import dataclasses

import numpy as np

MARGIN = 0.10  # Of the baseline's mean at the budget: "comparable" allows the arm at most this much worse.
WORDS = ("ahead", "comparable", "undecided", "behind")  # The rule's words, in the order tables count them.
POWER = 0.8  # The share of simulated studies that must reach a verdict.
SIMULATIONS = 2000
SEED_COUNTS = (*range(5, 21), 25, 30, 35, 40, 50, 60, 70, 80, 100, 125, 150, 200)  # Candidates, smallest first.
_Z = 1.959964  # The normal's 97.5% quantile.


def verdict(low: float, high: float, margin: float) -> str:
    """The rule's word for a difference's interval `[low, high]` with margin `margin` (> 0)."""
    if not margin > 0:
        raise ValueError(f"a verdict's margin must be > 0, got {margin!r}.")
    if low > 0:
        return "ahead"
    if high < 0:
        return "behind"
    return "comparable" if low > -margin else "undecided"


def margin_of(baseline_mean: float) -> float:
    """The declared margin for a baseline of this mean: `MARGIN` of its size (a positive number)."""
    return MARGIN * abs(float(baseline_mean)) or 1e-12  # A zero mean: any interval off zero decides.


@dataclasses.dataclass(frozen=True)
class Verdict:
    """A difference `arm - baseline` with its 95% interval and margin, and the rule's word for them."""

    difference: float
    low: float
    high: float
    margin: float

    @property
    def word(self) -> str:
        return verdict(self.low, self.high, self.margin)

    def shown(self, digits: int = 0) -> str:
        """`-19 [-285, +259]`, at `digits` decimals (one at least where the difference is under 1: +0.6, not +1)."""
        if digits == 0 and abs(self.difference) < 1:
            digits = 1
        return f"{self.difference:+.{digits}f} [{self.low:+.{digits}f}, {self.high:+.{digits}f}]"


def seeds_to_decide(
    a: np.ndarray, b: np.ndarray, power: float = POWER, simulations: int = SIMULATIONS, seed: int = 0
) -> int | None:
    """The fewest seeds an arm (of `SEED_COUNTS`) at which a study of `a` against `b`'s spread reaches a verdict
    other than undecided with probability `power`; None if not by the largest count.

    Each simulated study draws n values per arm from a normal with that arm's mean and standard deviation
    (ddof 1), and is read with a normal 95% interval and the margin of its own baseline mean.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    if min(len(a), len(b)) < 2:
        raise ValueError("seeds_to_decide needs at least 2 seeds an arm to estimate their spread.")
    rng = np.random.default_rng(seed)
    (ma, sa), (mb, sb) = (a.mean(), a.std(ddof=1)), (b.mean(), b.std(ddof=1))
    for n in SEED_COUNTS:
        xa = rng.normal(ma, sa, (simulations, n))
        xb = rng.normal(mb, sb, (simulations, n))
        d = xa.mean(1) - xb.mean(1)
        half = _Z * np.sqrt(xa.var(1, ddof=1) / n + xb.var(1, ddof=1) / n)
        low, high = d - half, d + half
        margin = MARGIN * np.abs(xb.mean(1))
        undecided = (low <= -margin) & (high >= 0) & ~(low > 0) & ~(high < 0)
        if 1.0 - undecided.mean() >= power:
            return n
    return None
