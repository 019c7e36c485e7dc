"""Our baseline against reference figures, one row a figure: a mean of several runs is held against our mean's
95% interval; a single run is one draw, so it is placed among our seeds instead.

Among our n seeds, one run of the same distribution lies above (or below) all of them with chance 1 in
n + 1, so with 5 seeds no single run can say "below" at 95%.
"""

from __future__ import annotations

import numpy as np

from eval.results.reference import Published
from eval.results.stats import MIN_SEEDS, mean_difference, t_quantile, welch_summary
from eval.results.tables import TaskResult


def held(tasks: list[TaskResult], baseline: str, published: Published):
    """`(task, our baseline's returns, their figure)` for each task that `published` has a figure for at its step."""
    for task in tasks:
        if task.step == published.step and task.env in published.scores and baseline in task.scores:
            yield task, task.scores[baseline], published.scores[task.env][0]


def two_sample(published: Published) -> bool:
    """Whether a set's figures come with the sample standard deviation over their seeds, for a two-sample test."""
    return bool(published.seeds and published.seeds > 1 and published.spread.startswith("sample std"))


def where(ours: np.ndarray, theirs: float, single: bool, spread: float | None = None, seeds: int | None = None) -> str:
    """Where a reference figure stands against our seeds: for a mean with its sample spread over `seeds`, a
    two-sample Welch interval of `ours - theirs`; for a mean alone, `below`, `above` or `within` our mean's
    interval; for a single run, its place among our seeds."""
    n = len(ours)
    if spread is not None and seeds and seeds > 1 and n >= MIN_SEEDS:
        d, se, df = welch_summary(ours, theirs, spread, seeds)
        half = t_quantile(df) * se
        said = "ours above it" if d - half > 0 else "ours below it" if d + half < 0 else "cannot tell apart"
        return f"{said}: ours - theirs {d:+.0f} [{d - half:+.0f}, {d + half:+.0f}] (two-sample Welch)"
    if single:
        above = int((ours > theirs).sum())
        if 0 < above < n or n < MIN_SEEDS:
            return f"among our seeds ({above} of {n} above it)"
        side = "above" if above == 0 else "below"  # No seed of ours above it: it lies above all of them.
        return f"{side} all {n} of our seeds (chance 1 in {n + 1} for one run of the same distribution)"
    _, low, high = mean_difference(ours, np.array([theirs]))  # The published mean is one fixed point.
    if low > 0:
        return "ours above it"
    if high < 0:
        return "ours below it"
    return "within our mean's interval"


def spread_of(published: Published, env: str) -> tuple[float | None, int | None]:
    """A figure's sample spread and seed count where the set gives them for a two-sample test, else (None, None)."""
    spread = published.scores[env][1]
    return (spread, published.seeds) if two_sample(published) and spread is not None else (None, None)


def against_references(tasks: list[TaskResult], baseline: str, sets: tuple[Published, ...]) -> str:
    """A markdown table: each reference figure at a table's budget beside our `baseline`'s mean, and where it stands."""
    lines = []
    for published in sets:
        for task, ours, theirs in held(tasks, baseline, published):
            single = published.seeds == 1
            runs = "1 run" if single else f"mean of {published.seeds} runs" if published.seeds else "a mean"
            lines.append(
                f"| {task.env.split(':')[-1]} | {task.step // 1000}k | {ours.mean():.0f} ({len(ours)} seeds) | "
                f"{theirs:.0f} | {published.agent}, {published.kind}: {published.source} ({runs}) | "
                f"{where(ours, theirs, single, *spread_of(published, task.env))} |"
            )
    if not lines:
        return ""
    head = [
        f"| task | step | our {baseline} | figure | its source | where it stands |",
        "|---|---|---|---|---|---|",
    ]
    return "\n".join(head + lines) + "\n"
