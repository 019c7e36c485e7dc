"""The statistics every results page uses: point estimates over seeds and their 95% intervals.

- `estimates`: mean and IQM of `[seeds, tasks]` scores with rliable's stratified-bootstrap intervals;
- `mean_difference`: `mean(a) - mean(b)` with a Welch t interval (closed form);
- `aggregate_difference`: the mean over tasks of each difference as a share of the baseline's progress over the
  uniform-random policy, with a delta-method t interval;
- `mean_band`: the percentile-bootstrap interval of the mean at each evaluation step (the curves' bands).

Every draw starts from a fixed seed, so a page regenerates byte for byte.
"""

from __future__ import annotations

import numpy as np

REPS = 2000  # Bootstrap resamples of a table's mean and IQM intervals: descriptive, no verdict is read from them.
BAND_REPS = 1000  # Of a curve's band at each step: its edges move by well under a line's width at this count.
MIN_SEEDS = 2  # Fewer seeds on either side give a zero-width interval: no verdict is drawn from them.


def at(seeds: list[dict], step: int) -> np.ndarray:
    """The returns at `step` of the seeds (as `eval.plot.load_groups` gives them) whose evaluations reach it."""
    values = []
    for s in seeds:
        where = np.nonzero(s["steps"] == step)[0]
        if len(where):
            values.append(s["returns"][where[0]])
    return np.array(values)


def estimates(scores: dict[str, np.ndarray], reps: int = REPS, seed: int = 0):
    """Mean and IQM with 95% stratified-bootstrap intervals, for `{agent: [seeds, tasks]}`.

    Each agent's draws start from `seed` on their own, so its interval depends on its scores only,
    not on which other agents share the table (a row stays put as other cells land).
    """
    from rliable import library as rly
    from rliable import metrics

    aggregate = lambda x: np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])
    points, intervals = {}, {}
    for agent, values in scores.items():
        np.random.seed(seed)  # rliable draws from numpy's global generator: fixed for a reproducible page.
        point, interval = rly.get_interval_estimates({agent: values}, aggregate, reps=reps)
        points[agent], intervals[agent] = point[agent], interval[agent]
    return points, intervals


def t_quantile(df: float) -> float:
    """The t distribution's 97.5% quantile at `df` degrees of freedom (the normal's at infinity)."""
    from scipy import stats

    return float(stats.t.ppf(0.975, df))


def _moments(x: np.ndarray) -> tuple[float, float, int]:
    """Mean, variance of the mean (0 for one value: a published figure is a fixed point) and count."""
    x = np.asarray(x, float)
    return float(x.mean()), (float(x.var(ddof=1)) / len(x) if len(x) > 1 else 0.0), len(x)


def _satterthwaite(parts: list[tuple[float, int]]) -> float:
    """Welch-Satterthwaite degrees of freedom of a sum of independent variance terms `(v, n)` (n - 1 df each)."""
    total = sum(v for v, _ in parts)
    tail = sum(v * v / (n - 1) for v, n in parts if n > 1 and v > 0)
    return total * total / tail if tail > 0 else float("inf")


def welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """`mean(a) - mean(b)`, its standard error and Welch's degrees of freedom (a `b` of one value is a fixed
    point: a one-sample t)."""
    d, se, df = welch_rows(np.asarray(a, float)[None], np.asarray(b, float)[None])
    return float(d[0]), float(se[0]), float(df[0])


def welch_rows(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`welch` for each row of `[rows, n]` arrays at once (a simulation's studies): differences, standard errors
    and degrees of freedom, each `[rows]`."""
    (ma, va, na), (mb, vb, nb) = _row_moments(a), _row_moments(b)
    return _welch(ma, va, na, mb, vb, nb)


def welch_summary(a: np.ndarray, mean: float, sd: float, n: int) -> tuple[float, float, float]:
    """`welch` of our seeds `a` against a published mean with its sample standard deviation over its `n` seeds: the
    two-sample comparison where a source gives its spread (a figure without one is `welch(a, [mean])`)."""
    (ma, va, na) = _row_moments(np.asarray(a, float)[None])
    d, se, df = _welch(ma, va, na, np.array([float(mean)]), np.array([float(sd) ** 2 / n]), int(n))
    return float(d[0]), float(se[0]), float(df[0])


def _welch(ma, va, na: int, mb, vb, nb: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Difference, standard error and Welch-Satterthwaite df from each side's means and variances of the mean."""
    total = va + vb
    tail = sum(v * v / (n - 1) for v, n in ((va, na), (vb, nb)) if n > 1)
    df = np.divide(total * total, tail, out=np.full(total.shape, np.inf), where=tail > 0)
    return ma - mb, np.sqrt(total), df


def _row_moments(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Each row's mean and variance of the mean (0 for one value), and the count."""
    n = x.shape[-1]
    v = x.var(-1, ddof=1) / n if n > 1 else np.zeros(x.shape[:-1])
    return x.mean(-1), v, n


def mean_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """`mean(a) - mean(b)` and its 95% Welch t interval.

    Chosen by coverage (`tests/test_coverage.py`): at 5 seeds an arm it covers about 95% with normal and with
    lognormal returns, where the percentile bootstrap covered about 88%. Closed form: no resampling error.
    """
    d, se, df = welch(a, b)
    half = t_quantile(df) * se if se > 0 else 0.0
    return d, d - half, d + half


def normalised_difference(a: np.ndarray, b: np.ndarray, floor: float) -> tuple[float, list[tuple[float, int]]]:
    """`(mean(a) - mean(b)) / (mean(b) - floor)`: the difference as a share of the baseline's progress over the
    uniform-random policy's return `floor`, and its delta-method variance terms `(v, n)` (the baseline's mean is
    in the denominator too, so its spread is carried, not treated as known)."""
    (ma, va, na), (mb, vb, nb) = _moments(a), _moments(b)
    progress = mb - floor
    if not progress > 0:
        raise ValueError(f"a normalised difference needs the baseline above the random policy ({mb} <= {floor}).")
    # The ratio's first-order expansion: d/d(ma) = 1/P, d/d(mb) = -(ma - floor)/P^2.
    return (ma - mb) / progress, [(va / progress**2, na), (vb * (ma - floor) ** 2 / progress**4, nb)]


def aggregate(pairs: list[tuple[np.ndarray, np.ndarray]], floors: list[float]) -> tuple[float, float, float]:
    """The mean over tasks of each task's `normalised_difference`, its standard error (delta method) and
    Welch-Satterthwaite degrees of freedom over every arm's and task's seeds: tasks weigh equally on one scale,
    the baseline's progress over the uniform-random policy on each."""
    if len(floors) != len(pairs):
        raise ValueError(f"aggregate: {len(pairs)} tasks but {len(floors)} random-policy returns.")
    points, parts = [], []
    for (a, b), floor in zip(pairs, floors):
        g, terms = normalised_difference(a, b, floor)
        points.append(g)
        parts += [(v / len(pairs) ** 2, n) for v, n in terms]
    return float(np.mean(points)), float(np.sqrt(sum(v for v, _ in parts))), _satterthwaite(parts)


def aggregate_difference(pairs: list[tuple[np.ndarray, np.ndarray]], floors: list[float]) -> tuple[float, float, float]:
    """`aggregate`'s point and its 95% t interval."""
    point, se, df = aggregate(pairs, floors)
    half = t_quantile(df) * se if se > 0 else 0.0
    return point, point - half, point + half


def mean_band(values: np.ndarray, reps: int = BAND_REPS, seed: int = 0) -> np.ndarray:
    """The 95% percentile-bootstrap interval of the mean over seeds at each step: `[steps, 2]` for `[seeds, steps]`.

    Seeds are resampled whole (one draw of seed indices serves every step), as a curve is one seed's run.
    """
    rng = np.random.default_rng(seed)
    index = rng.integers(0, values.shape[0], (reps, values.shape[0]))
    means = values[index].mean(1)  # [reps, steps]
    return np.percentile(means, [2.5, 97.5], axis=0).T
