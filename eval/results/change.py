"""The change between two studies of one task and arm, described, not tested.

Two studies differ in more than the one setting that sets them apart (their seeds, their code's commit, on DMC
their precision), so the difference of their means is a description of how far a number moved, with a Welch
interval for its scale, and no verdict word.
"""

from __future__ import annotations

import numpy as np

from eval.results.numbers import decimals, mean_sd, scale_of
from eval.results.stats import MIN_SEEDS, at, mean_difference


def _difference(x: np.ndarray, y: np.ndarray) -> tuple[str, str, str]:
    """`x`'s and `y`'s mean ± sd (seeds), and `x - y` with its 95% Welch interval, at the decimals of their size."""
    digits = decimals(*scale_of(x), *scale_of(y))
    d, low, high = mean_difference(x, y)
    return mean_sd(x, digits), mean_sd(y, digits), f"{d:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}]"


def change_table(old, new, step: int, arms: tuple[str, ...], old_name: str, new_name: str) -> str:
    """A row per task and arm both studies have at `step` (`{(env, arm): seeds}` as `eval.plot.load_groups`):
    each study's mean ± sample std (seeds), and `new - old` with its 95% Welch interval; a sentence where none has."""
    lines = [
        f"| task | arm | {old_name} | {new_name} | {new_name} - {old_name} [95% Welch] | precisions |",
        "|---|---|---|---|---|---|",
    ]
    for env in sorted({e for e, _ in new}):
        for arm in arms:
            a, b = at(new.get((env, arm), []), step), at(old.get((env, arm), []), step)
            if min(len(a), len(b)) < MIN_SEEDS:
                continue
            new_said, old_said, change = _difference(a, b)
            kinds = [sorted({s.get("precision", "float32") for s in g.get((env, arm), [])}) for g in (old, new)]
            precisions = " / ".join("+".join(k) for k in kinds)
            lines.append(f"| {env} | {arm} | {old_said} | {new_said} | {change} | {precisions} |")
    if len(lines) == 2:
        return f"No task has both studies' cells at {step // 1000}k yet.\n"
    return (
        f"Mean ± sample standard deviation over seeds (their number), at {step // 1000}k; a description of two "
        "studies, which differ in their seeds and code as well, so no verdict is read from it:\n\n"
        + "\n".join(lines)
        + "\n"
    )


def replication_table(
    first: list[dict], second: list[dict], before: list[dict], step: int, names: tuple[str, str, str]
) -> str:
    """One config's cells from two studies on seeds of their own (`first`, `second`), and the change from an
    earlier protocol's cells (`before`) re-read on both together; `names` label the three as
    (first, second, before). Described, not tested: no study declared this reading before its data."""
    a, b, old = at(first, step), at(second, step), at(before, step)
    if min(len(a), len(b), len(old)) < MIN_SEEDS:
        return ""
    both = np.concatenate([a, b])
    rows = []
    for label, x, y in (
        (f"{names[1]} - {names[0]} (the same config)", b, a),
        (f"{names[0]} - {names[2]} (the finding)", a, old),
        (f"{names[1]} - {names[2]} (its replication)", b, old),
        (f"both together - {names[2]}", both, old),
    ):
        rows.append("| " + " | ".join((label, *_difference(x, y))) + " |")
    return "\n".join(["| difference | mean ± sd (seeds) | against | 95% Welch |", "|---|---|---|---|", *rows]) + "\n"
