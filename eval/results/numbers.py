"""How a page writes returns over seeds: at decimals that keep their leading two digits.

Whole numbers suit returns in the hundreds; Reacher's lie between -10 and 0, where `-4 ± 0` would hide a spread
of 0.3 and a change of 0.5.
"""

from __future__ import annotations

import numpy as np


def decimals(*values: float) -> int:
    """Decimals for numbers of these sizes (a row's means and spreads): 0 from 10 up, 1 from 1, 2 below."""
    scale = max((abs(v) for v in values), default=0.0)
    return 0 if scale >= 10 else 1 if scale >= 1 else 2


def scale_of(x: np.ndarray) -> tuple[float, ...]:
    """The sizes `decimals` reads of seeds' returns: their mean, and their sample std where there are two."""
    return (float(x.mean()), float(x.std(ddof=1))) if len(x) > 1 else (float(x.mean()),)


def plus_minus(mean: float, spread: float | None, digits: int | None = None) -> str:
    """`517 ± 60`, or `517` without a spread, at `digits` decimals (by their own size where None)."""
    if digits is None:
        digits = decimals(mean, *([] if spread is None else [spread]))
    return f"{mean:.{digits}f}" + ("" if spread is None else f" ± {spread:.{digits}f}")


def mean_sd(x: np.ndarray, digits: int | None = None) -> str:
    """`517 ± 60 (5)`: the mean ± sample std (ddof 1) over seeds and their number, at `digits` decimals (by their
    own size where None)."""
    spread = float(x.std(ddof=1)) if len(x) > 1 else None
    return f"{plus_minus(float(x.mean()), spread, digits)} ({len(x)})"
