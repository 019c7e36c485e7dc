"""What a difference's interval allows against a margin; what a claim over tasks reads; what the design can show.

The rule (for `arm - baseline`, a 95% interval `[low, high]` and a margin `m > 0`):

    ahead       low > 0                the arm is better
    comparable  -m < low <= 0          the arm is at most m worse: non-inferior by the margin (where
                                       high < 0 too, it is worse, but within the margin, and the cell says so)
    behind      high < -m              the arm is worse by more than the margin
    undecided   otherwise              the interval holds -m: both "within the margin" and "worse by more"

The margin is `MARGIN` (10%) of the baseline's progress over the uniform-random policy at the budget on a task
(`margin_of`: its mean less the random policy's return, read from every cell's random-phase episodes), so it
means the same on every task whatever the reward's offset; over tasks, differences are divided by that same
progress and averaged with equal weights, and the margin is `MARGIN` itself.

A claim "comparable or better on every task" (`claim`) **holds** where every task is ahead or comparable: an
intersection-union test, each task's one-sided 2.5% test of non-inferiority, needs no multiplicity correction.
It **fails** where Holm's step-down over the family of the tasks' one-sided tests of "worse by more than the
margin" rejects one at 2.5% (Holm controls the family-wise error of any "behind" it names). Otherwise it is
**not shown**. `operating` simulates the rule at a design's own means and spreads, so a page can say how often
a claim would hold, fail or not be shown if the arm were the baseline's equal, or worse by the margin.

`seeds_to_decide` is a post-hoc estimate, worded as an order of magnitude with its range over resampled inputs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from eval.results.stats import welch_rows

MARGIN = 0.10  # Of the baseline's progress over random at the budget: "comparable" allows at most this much worse.
WORDS = ("ahead", "comparable", "undecided", "behind")  # The rule's words, in the order tables count them.
CLAIMS = ("holds", "fails", "not shown")
ALPHA = 0.025  # One-sided: the level of each side of a 95% interval.
POWER = 0.8  # The share of simulated studies that must reach a verdict.
SIMULATIONS = 2000  # Of `operating`: shares to about +-1 percentage point (binomial, at 2000).
RESAMPLES = 200  # Of `seeds_to_decide`'s inputs, for its range.
SEED_COUNTS = (*range(5, 21), 25, 30, 35, 40, 50, 60, 70, 80, 100, 125, 150, 200)  # Candidates, smallest first.
_Z = 1.959964  # The normal's 97.5% quantile.


def verdict(low: float, high: float, margin: float) -> str:
    """The rule's word for a difference's interval `[low, high]` with margin `margin` (> 0)."""
    if not margin > 0:
        raise ValueError(f"a verdict's margin must be > 0, got {margin!r}.")
    if low > 0:
        return "ahead"
    if low > -margin:
        return "comparable"
    if high < -margin:
        return "behind"
    return "undecided"


def margin_of(baseline_mean: float, floor: float = 0.0) -> float:
    """The margin for a baseline of this mean over a random policy returning `floor`: `MARGIN` of its progress
    (a baseline not above random has no progress to take a share of: any interval off zero then decides)."""
    return MARGIN * max(float(baseline_mean) - float(floor), 0.0) or 1e-12


@dataclasses.dataclass(frozen=True)
class Verdict:
    """A difference `arm - baseline` with its 95% interval and margin, and the rule's word for them.

    `se` and `df` (the t interval's standard error and degrees of freedom) give the one-sided test a claim's
    Holm step uses; a verdict made without them (a constructed one) enters a claim by its interval alone."""

    difference: float
    low: float
    high: float
    margin: float
    se: float | None = None
    df: float | None = None

    @property
    def word(self) -> str:
        return verdict(self.low, self.high, self.margin)

    @property
    def within(self) -> bool:
        """Worse (the whole interval below zero) but within the margin: comparable, and said so."""
        return self.word == "comparable" and self.high < 0

    @property
    def said(self) -> str:
        """The word as a cell says it: `comparable (worse, within the margin)` where `within`."""
        return self.word + (" (worse, within the margin)" if self.within else "")

    def p_behind(self) -> float:
        """The one-sided p-value of "worse by more than the margin" (H0: difference >= -margin)."""
        if self.se is None or self.df is None or not self.se > 0:
            return 0.0 if self.high < -self.margin else 1.0
        from scipy import stats

        return float(stats.t.cdf((self.difference + self.margin) / self.se, self.df))

    def shown(self, digits: int = 0) -> str:
        """`-19 [-285, +259]`, at `digits` decimals (one at least where the difference is under 1: +0.6, not +1)."""
        if digits == 0 and abs(self.difference) < 1:
            digits = 1
        return f"{self.difference:+.{digits}f} [{self.low:+.{digits}f}, {self.high:+.{digits}f}]"


def holm_behind(verdicts: list[Verdict], alpha: float = ALPHA) -> list[bool]:
    """Which of a family's "behind" hypotheses Holm's step-down rejects at family-wise level `alpha`."""
    p = [v.p_behind() for v in verdicts]
    order = sorted(range(len(p)), key=p.__getitem__)
    rejected = [False] * len(p)
    for rank, i in enumerate(order):
        if p[i] > alpha / (len(p) - rank):
            break
        rejected[i] = True
    return rejected


def claim(verdicts: list[Verdict], tasks: int) -> str:
    """`holds`, `fails` or `not shown` for "comparable or better on every one of `tasks` tasks" (module docstring);
    `not shown` too while tasks lack a verdict, unless the claim already fails."""
    if any(holm_behind(verdicts)):
        return "fails"
    if len(verdicts) == tasks and all(v.word in ("ahead", "comparable") for v in verdicts):
        return "holds"
    return "not shown"


def operating(
    baselines: list[tuple[float, float, float]], seeds: int = 5, simulations: int = SIMULATIONS, seed: int = 0
) -> dict[str, dict[str, float]]:
    """The claim rule's operating characteristics at a design: `{"equal": shares, "worse": shares}`, each the share
    of simulated studies that read holds, fails and not shown where the arm equals the baseline on every task, and
    where it is worse by the margin (`MARGIN` of the baseline's progress) on every task.

    `baselines` holds each task's `(mean, sd, floor)`: the baseline's mean and sample spread over its seeds and the
    random policy's return; each study draws `seeds` normal values an arm a task and reads them as `claim` does
    (vectorised over studies: Holm's first step decides whether any "behind" is rejected)."""
    from scipy import stats

    rng = np.random.default_rng(seed)
    out = {}
    for case, shift in (("equal", 0.0), ("worse", 1.0)):
        lows, p = [], []
        for mean, sd, floor in baselines:
            a = rng.normal(mean - shift * margin_of(mean, floor), sd, (simulations, seeds))
            b = rng.normal(mean, sd, (simulations, seeds))
            d, se, df = welch_rows(a, b)
            margin = MARGIN * np.maximum(b.mean(1) - floor, 0.0) + 1e-12
            lows.append(d - stats.t.ppf(1 - ALPHA, df) * se + margin)  # > 0: comparable or ahead.
            p.append(stats.t.cdf((d + margin) / se, df))
        holds = (np.array(lows) > 0).all(0)
        fails = np.array(p).min(0) <= ALPHA / len(baselines)
        shares = {"holds": float(holds.mean()), "fails": float(fails.mean())}
        out[case] = {**shares, "not shown": 1.0 - shares["holds"] - shares["fails"]}
    return out


def magnitude(n: int | None) -> str:
    """An order of magnitude for a seed count: `under 10`, `tens`, `hundreds`, None past the largest count."""
    if n is None:
        return "hundreds or more"
    return "under 10" if n < 10 else "tens" if n < 100 else "hundreds"


def _needed(d, sa, sb, margin, power: float) -> np.ndarray:
    """For arrays of true differences and spreads: the index into `SEED_COUNTS` of the fewest seeds at which a
    normal-theory study decides (its interval off -margin) with probability `power`; `len(SEED_COUNTS)` if none."""
    from scipy.special import ndtr

    n = np.asarray(SEED_COUNTS, float)[None, :]
    se = np.sqrt((np.asarray(sa)[:, None] ** 2 + np.asarray(sb)[:, None] ** 2) / n)
    shift = (np.asarray(d)[:, None] + np.asarray(margin)[:, None]) / np.where(se > 0, se, np.inf)
    decided = (ndtr(shift - _Z) + ndtr(-shift - _Z) >= power) | (se == 0)
    return np.where(decided.any(1), decided.argmax(1), len(SEED_COUNTS))


def seeds_to_decide(
    a: np.ndarray, b: np.ndarray, floor: float = 0.0, power: float = POWER, resamples: int = RESAMPLES, seed: int = 0
) -> tuple[int | None, int | None, int | None]:
    """Post hoc: the seeds an arm at which a study of `a` against `b` would decide (its interval off the margin)
    with probability `power`, taking the observed means and spreads as the truth; and the 10th and 90th percentile
    of that count over `resamples` studies resampled from the seeds (None: past the largest of `SEED_COUNTS`).

    The point is a plug-in estimate: the range is what it is worth, and pages word it as an order of magnitude."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if min(len(a), len(b)) < 2:
        raise ValueError("seeds_to_decide needs at least 2 seeds an arm to estimate their spread.")
    rng = np.random.default_rng(seed)
    xa = np.vstack([a, a[rng.integers(0, len(a), (resamples, len(a)))]])  # Row 0: the observed seeds.
    xb = np.vstack([b, b[rng.integers(0, len(b), (resamples, len(b)))]])
    margin = MARGIN * np.maximum(xb.mean(1) - floor, 0.0) + 1e-12
    found = _needed(xa.mean(1) - xb.mean(1), xa.std(1, ddof=1), xb.std(1, ddof=1), margin, power)
    count = lambda i: SEED_COUNTS[int(i)] if i < len(SEED_COUNTS) else None
    low, high = np.sort(found[1:])[[len(found[1:]) // 10, (9 * len(found[1:])) // 10]]
    return count(found[0]), count(low), count(high)
