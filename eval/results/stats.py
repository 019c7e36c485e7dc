"""The statistics every results page uses: point estimates over seeds and their 95% bootstrap intervals.

- `estimates`: mean and IQM of `[seeds, tasks]` scores with rliable's stratified-bootstrap intervals;
- `mean_difference`: `mean(a) - mean(b)`, seeds resampled within each arm (percentile bootstrap);
- `aggregate_difference`: the same over tasks, each task's difference divided by its normaliser;
- `mean_band`: the percentile-bootstrap interval of the mean at each evaluation step (the curves' bands).

Every draw starts from a fixed seed, so a page regenerates byte for byte.
"""

from __future__ import annotations

import numpy as np

REPS = 5000  # Bootstrap resamples of a table's intervals.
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


def mean_difference(a: np.ndarray, b: np.ndarray, reps: int = REPS, seed: int = 0) -> tuple[float, float, float]:
    """`mean(a) - mean(b)` and its 95% percentile-bootstrap interval (seeds resampled within each agent)."""
    rng = np.random.default_rng(seed)
    draws = rng.choice(a, (reps, len(a))).mean(1) - rng.choice(b, (reps, len(b))).mean(1)
    low, high = np.percentile(draws, [2.5, 97.5])
    return float(a.mean() - b.mean()), float(low), float(high)


def aggregate_difference(
    pairs: list[tuple[np.ndarray, np.ndarray]], norm: float | list[float], reps: int = REPS, seed: int = 0
) -> tuple[float, float, float]:
    """The mean over tasks of `(mean(a) - mean(b)) / norm`, with a 95% interval resampling seeds within each task.

    `norm` is one score for every task, or one per pair (each task's normalising score in a reference).
    """
    norms = [float(norm)] * len(pairs) if np.isscalar(norm) else [float(n) for n in norm]
    if len(norms) != len(pairs):
        raise ValueError(f"aggregate_difference: {len(pairs)} tasks but {len(norms)} normalising scores.")
    rng = np.random.default_rng(seed)
    draws = np.zeros(reps)
    for (a, b), n in zip(pairs, norms):
        draws += (rng.choice(a, (reps, len(a))).mean(1) - rng.choice(b, (reps, len(b))).mean(1)) / n
    draws /= len(pairs)
    low, high = np.percentile(draws, [2.5, 97.5])
    point = float(np.mean([(a.mean() - b.mean()) / n for (a, b), n in zip(pairs, norms)]))
    return point, float(low), float(high)


def mean_band(values: np.ndarray, reps: int = BAND_REPS, seed: int = 0) -> np.ndarray:
    """The 95% percentile-bootstrap interval of the mean over seeds at each step: `[steps, 2]` for `[seeds, steps]`.

    Seeds are resampled whole (one draw of seed indices serves every step), as a curve is one seed's run.
    """
    rng = np.random.default_rng(seed)
    index = rng.integers(0, values.shape[0], (reps, values.shape[0]))
    means = values[index].mean(1)  # [reps, steps]
    return np.percentile(means, [2.5, 97.5], axis=0).T
