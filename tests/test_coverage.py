"""The intervals cover: at 5 seeds an arm, a nominal 95% interval of a difference of means, and of the aggregate
over tasks, holds the true difference in at least 93% of simulated studies, with normal and with skewed returns.

This is what chose Welch's t (and the delta method over tasks): the percentile bootstrap the pages used before
covered about 88% here. Where it does not reach 93%, the verdicts page says so: a strongly skewed arm against a
much tighter one (lognormal sigma 0.5 against a normal a quarter of its spread covers about 92%). Both figures the
pages quote are measured by the last two tests.
"""

import numpy as np
import pytest

from eval.results.stats import aggregate_difference, mean_difference

SEEDS = 5
STUDIES = 4000  # Coverage to about +-0.35 percentage points (binomial at 95%).
FLOOR = 0.93


def _lognormal(rng, sigma: float, scale: float, shape):
    """Lognormal returns, rescaled so their mean is `scale`: skewed to the right, as seeds' returns often are."""
    return scale * rng.lognormal(0.0, sigma, shape) / np.exp(sigma**2 / 2)


CASES = {
    "normal, equal spreads": (lambda r, s: r.normal(100, 20, s), lambda r, s: r.normal(90, 20, s), 10.0),
    "normal, unequal spreads": (lambda r, s: r.normal(100, 10, s), lambda r, s: r.normal(90, 40, s), 10.0),
    "lognormal, both arms": (
        lambda r, s: _lognormal(r, 0.5, 200, s),
        lambda r, s: _lognormal(r, 0.5, 100, s),
        100.0,
    ),
    "lognormal against normal, the same spread": (
        lambda r, s: _lognormal(r, 0.5, 100, s),
        lambda r, s: r.normal(100, 100 * np.sqrt(np.exp(0.25) - 1), s),
        0.0,
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_difference_of_means_covers(case):
    draw_a, draw_b, true = CASES[case]
    rng = np.random.default_rng(0)
    a, b = draw_a(rng, (STUDIES, SEEDS)), draw_b(rng, (STUDIES, SEEDS))
    covered = np.mean([low <= true <= high for _, low, high in map(mean_difference, a, b)])
    assert covered >= FLOOR, f"{case}: {covered:.3f}"


@pytest.mark.parametrize("skewed", [False, True])
def test_the_aggregate_over_tasks_covers(skewed):
    """Six tasks of different scales and floors, the arm 5% of each baseline's progress ahead."""
    rng = np.random.default_rng(1)
    base = np.array([500.0, 1000.0, 50.0, 40.0, 800.0, 600.0])
    floors = np.array([0.0, 20.0, -40.0, 0.0, 0.0, 100.0])
    arm = base + 0.05 * (base - floors)
    true = float(np.mean((arm - base) / (base - floors)))
    covered = 0
    for _ in range(STUDIES // 2):
        if skewed:
            pairs = [(_lognormal(rng, 0.3, m, SEEDS), _lognormal(rng, 0.3, b, SEEDS)) for m, b in zip(arm, base)]
        else:
            pairs = [(rng.normal(m, 0.25 * b, SEEDS), rng.normal(b, 0.25 * b, SEEDS)) for m, b in zip(arm, base)]
        _, low, high = aggregate_difference(pairs, list(floors))
        covered += low <= true <= high
    assert covered / (STUDIES // 2) >= FLOOR, covered / (STUDIES // 2)


def test_the_intervals_are_closed_form_so_no_resampling_seed_moves_them():
    a, b = np.array([1.0, 2.0, 4.0, 3.0, 5.0]), np.array([2.0, 2.5, 1.0, 3.0, 2.0])
    np.random.seed(0)
    first = mean_difference(a, b)
    np.random.seed(1)
    assert mean_difference(a, b) == first


def test_the_percentile_bootstrap_the_pages_used_before_covers_about_88_percent():
    """The figure the verdicts page quotes for the interval it replaced: 1000 resamples a study, as before."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(100, 20, (STUDIES, SEEDS)), rng.normal(90, 20, (STUDIES, SEEDS))
    covered, chunk, reps = 0, 500, 1000
    for k in range(0, STUDIES, chunk):
        means = [
            np.take_along_axis(
                np.repeat(x[k : k + chunk, None, :], reps, 1), rng.integers(0, SEEDS, (chunk, reps, SEEDS)), 2
            ).mean(2)
            for x in (a, b)
        ]
        low, high = np.percentile(means[0] - means[1], [2.5, 97.5], axis=1)
        covered += int(((low <= 10.0) & (10.0 <= high)).sum())
    assert 0.85 <= covered / STUDIES <= 0.90, covered / STUDIES


def test_a_skewed_arm_against_a_far_tighter_one_covers_about_92_percent_as_the_verdicts_page_says():
    """The measured shortfall the page states: lognormal (sigma 0.5) against a normal a quarter of its spread."""
    from scipy import stats

    from eval.results.stats import welch_rows

    rng = np.random.default_rng(0)
    spread = 100 * np.sqrt(np.exp(0.25) - 1)
    a, b = _lognormal(rng, 0.5, 100, (STUDIES, SEEDS)), rng.normal(100, spread / 4, (STUDIES, SEEDS))
    d, se, df = welch_rows(a, b)
    half = stats.t.ppf(0.975, df) * se
    covered = float(np.mean((d - half <= 0.0) & (0.0 <= d + half)))
    assert 0.90 <= covered < FLOOR, covered  # Short of the floor the other cases pass: said, not hidden.
