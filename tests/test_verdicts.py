"""The four-word rule, the three-way claim with Holm, what a design can show, the seeds a study would need, and
steadiness, on constructed data with known answers."""

import math

import numpy as np
import pytest

from eval.plot import find_runs, load_groups
from eval.results import comparisons as cmp
from eval.results.verdicts import (
    ALPHA,
    MARGIN,
    Verdict,
    claim,
    holm_behind,
    magnitude,
    margin_of,
    operating,
    seeds_to_decide,
    verdict,
)
from tests.fakes import fake_run


@pytest.mark.parametrize(
    "low, high, margin, word",
    [
        (1, 5, 10, "ahead"),  # Above zero.
        (-5, -1, 10, "comparable"),  # Wholly inside (-m, 0): worse, but by less than the margin.
        (-20, -12, 10, "behind"),  # Wholly below -m: worse by more than the margin.
        (-8, 5, 10, "comparable"),  # Spans zero, above minus the margin: at most the margin worse.
        (-12, 5, 10, "undecided"),  # Holds -m: both "within the margin" and "worse by more" are allowed.
        (-12, -3, 10, "undecided"),  # Worse, but whether by more than the margin the data cannot say.
        (-10, 5, 10, "undecided"),  # On the margin's edge is not above it.
        (-30, -10, 10, "undecided"),  # Nor below it.
        (-8, 0, 10, "comparable"),
    ],
)
def test_the_four_word_rule(low, high, margin, word):
    assert verdict(low, high, margin) == word


def test_an_interval_inside_minus_the_margin_and_zero_says_it_is_worse_within_the_margin():
    inside = Verdict(-3.0, -5.0, -1.0, 10.0)
    assert inside.word == "comparable" and inside.within and inside.said == "comparable (worse, within the margin)"
    assert not Verdict(1.0, -5.0, 7.0, 10.0).within


def test_a_margin_is_a_tenth_of_the_baselines_progress_over_the_random_policy():
    with pytest.raises(ValueError, match="margin must be > 0"):
        verdict(-1, 1, 0)
    assert MARGIN == 0.10
    assert margin_of(556.0, 18.0) == pytest.approx(53.8)
    assert margin_of(-4.0, -43.0) == pytest.approx(3.9)  # Reacher: negative returns, a positive progress.
    assert margin_of(-50.0, -43.0) == pytest.approx(1e-12)  # Not above random: no progress to take a share of.
    assert Verdict(-18.6, -285.4, 259.1, 55.6).shown() == "-19 [-285, +259]"


def _t_verdict(d: float, se: float, margin: float, df: float = 8.0) -> Verdict:
    from eval.results.stats import t_quantile

    half = t_quantile(df) * se
    return Verdict(d, d - half, d + half, margin, se, df)


@pytest.mark.parametrize(
    "differences, tasks, expected",
    [
        ([+5, 0, 0], 3, "holds"),  # Every task ahead or comparable.
        ([0, 0], 3, "not shown"),  # A task without a verdict: not shown, unless it already fails.
        ([0, -10, 0], 3, "not shown"),  # Undecided on one: its interval holds -m.
        ([0, -5, 0], 3, "holds"),  # Worse on one, but within the margin: comparable, so the claim holds.
        ([0, -40, 0], 3, "fails"),  # Far behind on one: Holm rejects it.
        ([-40], 3, "fails"),  # One behind fails it whatever the rest will say.
    ],
)
def test_the_claim_holds_fails_or_is_not_shown(differences, tasks, expected):
    verdicts = [_t_verdict(d, 1.0, 10.0) for d in differences]
    assert claim(verdicts, tasks) == expected


def test_holm_needs_more_than_one_interval_below_the_margin_in_a_family():
    """An interval just below -m rejects at 2.5% alone, but not at 2.5% / 6 among six: the claim is not 'fails'."""
    just = _t_verdict(-10.0 - 2.5 * 1.0, 1.0, 10.0)  # p about 0.02 against -m at 8 df.
    assert just.word == "behind" and ALPHA / 6 < just.p_behind() < ALPHA
    level = [_t_verdict(0.0, 1.0, 10.0)] * 5
    assert holm_behind([just, *level]) == [False] * 6 and claim([just, *level], 6) == "not shown"
    far = _t_verdict(-30.0, 1.0, 10.0)
    assert holm_behind([far, *level]) == [True] + [False] * 5 and claim([far, *level], 6) == "fails"


def test_under_a_true_null_the_claim_fails_rarely_and_the_design_says_how_often_it_could_hold():
    """Identical arms on six tasks at SAC-like spreads: "fails" at most the family's 2.5% (Holm), never "holds" in
    more than a few percent; an arm worse by the margin everywhere holds at most 2.5% (the intersection-union test)."""
    design = [(1000.0, 250.0, 0.0), (500.0, 150.0, 20.0), (50.0, 8.0, 0.0)] * 2
    oc = operating(design)
    for case in ("equal", "worse"):
        assert sum(oc[case].values()) == pytest.approx(1.0)
    assert oc["equal"]["fails"] <= ALPHA + 0.01
    assert oc["worse"]["holds"] <= ALPHA + 0.01
    tight = operating([(1000.0, 10.0, 0.0)] * 6)  # A spread far inside the margin: the claim can hold.
    assert tight["equal"]["holds"] > 0.9 and tight["worse"]["holds"] < 0.05


def test_the_simulations_move_no_word_between_resampling_seeds():
    design = [(1000.0, 250.0, 0.0), (500.0, 150.0, 20.0), (50.0, 8.0, 0.0)] * 2
    for case in ("equal", "worse"):
        first, second = operating(design, seed=0)[case], operating(design, seed=1)[case]
        assert all(abs(first[c] - second[c]) < 0.03 for c in first), (first, second)
    a, b = _exact(100.0, 10.0), _exact(100.0, 10.0)
    assert len({magnitude(seeds_to_decide(a, b, seed=s)[0]) for s in range(5)}) == 1


def _exact(mean: float, sd: float, n: int = 5) -> np.ndarray:
    """`n` values whose mean and sample standard deviation are exactly `mean` and `sd`."""
    z = np.arange(n, dtype=float) - (n - 1) / 2
    return mean + sd * z / z.std(ddof=1)


def test_seeds_to_decide_matches_the_normal_power_calculation():
    """Two arms of mean 100 and sd 10, margin 10: deciding needs the interval off -10, which a study reaches with
    80% power at se <= 10 / (1.96 + 0.84), n >= 2 * 10^2 * (2.8 / 10)^2 = 15.7 seeds an arm."""
    a = b = _exact(100.0, 10.0)
    n, low, high = seeds_to_decide(a, b)
    assert 14 <= n <= 19, n
    assert low <= n and (high is None or high >= n)  # The range of the post-hoc estimate holds it.
    wider, _, _ = seeds_to_decide(_exact(100.0, 20.0), _exact(100.0, 20.0))  # Twice the spread: about 4x the seeds.
    assert 50 <= wider <= 80, wider
    assert seeds_to_decide(_exact(100.0, 1.0), _exact(100.0, 1.0))[0] == 5  # Already decided at 5.
    assert (magnitude(5), magnitude(35), magnitude(150), magnitude(None)) == (
        "under 10",
        "tens",
        "hundreds",
        "hundreds or more",
    )


def test_a_spread_far_wider_than_the_margin_is_not_decided_by_any_count_tried():
    """sd 300 against a margin of 10 would need about 2 * 300^2 * (2.8 / 10)^2, some 14,000 seeds an arm."""
    assert seeds_to_decide(_exact(100.0, 300.0), _exact(100.0, 300.0))[0] is None


def test_a_difference_twice_the_margin_below_is_decided_behind_by_enough_seeds():
    n, _, _ = seeds_to_decide(_exact(80.0, 10.0), _exact(100.0, 10.0))
    assert n is not None and n < 20


def test_seeds_to_decide_needs_a_spread():
    with pytest.raises(ValueError, match="at least 2 seeds"):
        seeds_to_decide(np.array([1.0]), np.array([1.0, 2.0]))


def _runs(tmp_path, arm_returns: dict[str, list[list[float]]], env: str = "dmc:a-run", random=(0.0,)):
    """Runs of each arm, one a seed, each with its returns at 1000, 2000, ... steps and random episodes `random`."""
    for arm, seeds in arm_returns.items():
        for seed, returns in enumerate(seeds):
            fake_run(tmp_path, env, arm, seed, returns, random=list(random))
    return load_groups(find_runs([str(tmp_path)]))


def test_the_margin_is_measured_from_the_random_phase_episodes(tmp_path):
    sac = [[100 + d] for d in (-4, -2, 0, 2, 4)]
    groups = _runs(tmp_path, {"sac": sac, "arm": sac}, random=(10.0, 30.0))
    assert cmp.floor(groups, "dmc:a-run") == pytest.approx(20.0)
    assert cmp.comparison(groups, "dmc:a-run", "arm", "sac", 1000).verdict.margin == pytest.approx(8.0)


def test_a_seeds_random_phase_counts_once_however_many_arms_share_it(tmp_path):
    sac = [[100 + d] for d in (-4, -2, 0, 2, 4)]
    two = _runs(tmp_path / "two", {"sac": sac, "arm": sac}, random=(10.0, 30.0))
    four = _runs(tmp_path / "four", {"sac": sac, "arm": sac, "b": sac, "c": sac}, random=(10.0, 30.0))
    # 5 seeds of 2 episodes, whatever the arms: adding arms must not shrink the stated standard error.
    assert len(cmp.random_episodes(two, "dmc:a-run")) == len(cmp.random_episodes(four, "dmc:a-run")) == 10
    assert cmp.floors_said(two, ["dmc:a-run"]) == cmp.floors_said(four, ["dmc:a-run"])
    other = _runs(tmp_path / "other", {"sac": sac}, random=(12.0, 28.0))  # Other episodes of the same seeds count.
    merged = {**four, ("dmc:a-run", "sb3"): other[("dmc:a-run", "sac")]}
    assert len(cmp.random_episodes(merged, "dmc:a-run")) == 20


def test_an_interval_inside_the_margin_is_comparable_and_one_straddling_it_undecided(tmp_path):
    sac = [[100 + d] for d in (-4, -2, 0, 2, 4)]
    close = [[99 + d] for d in (-4, -2, 0, 2, 4)]  # 1 below, interval about [-5, +3]: inside the margin of 10.
    spread = [[99 + 10 * d] for d in (-4, -2, 0, 2, 4)]  # 1 below, interval about [-25, +23]: straddles it.
    groups = _runs(tmp_path, {"sac": sac, "close": close, "spread": spread})
    near = cmp.comparison(groups, "dmc:a-run", "close", "sac", 1000)
    wide = cmp.comparison(groups, "dmc:a-run", "spread", "sac", 1000)
    assert near.verdict.word == "comparable" and near.verdict.margin == pytest.approx(10.0)
    assert wide.verdict.word == "undecided" and wide.to_decide is not None and wide.to_decide[0] > 5
    assert near.to_decide is None  # Only an undecided verdict is given a seed count.


def test_a_verdict_that_flips_between_evaluations_is_unsteady_with_their_numbers(tmp_path):
    base = [[100 + d] * 3 for d in (-2, -1, 0, 1, 2)]
    # Behind at 1000 (by 50), comparable at 2000 (level), ahead at 3000 (by 50).
    flips = [[50 + d, 100 + d, 150 + d] for d in (-2, -1, 0, 1, 2)]
    held = [[150 + d] * 3 for d in (-2, -1, 0, 1, 2)]
    groups = _runs(tmp_path, {"sac": base, "flips": flips, "held": held})
    flip = cmp.comparison(groups, "dmc:a-run", "flips", "sac", 3000)
    assert flip.verdict.word == "ahead" and not flip.steady
    assert [(s, v.word) for s, v in flip.before] == [(1000, "behind"), (2000, "comparable")]
    row = cmp.table([flip]).splitlines()[-1]
    assert "| **ahead** | 1k behind, -50 [" in row and "; 2k comparable, +0.0 [" in row  # Under 1 keeps a decimal.
    steady = cmp.comparison(groups, "dmc:a-run", "held", "sac", 3000)
    assert steady.steady and cmp.table([steady]).splitlines()[-1].endswith("| **ahead** | steady | - |")


def test_an_undecided_row_says_post_hoc_how_many_seeds_would_decide_it_as_an_order_of_magnitude(tmp_path):
    sac = [[100 + 10 * d] for d in (-4, -2, 0, 2, 4)]
    arm = [[99 + 10 * d] for d in (-4, -2, 0, 2, 4)]
    row = cmp.table([cmp.comparison(_runs(tmp_path, {"sac": sac, "arm": arm}), "dmc:a-run", "arm", "sac", 1000)])
    assert "| **undecided** | - | hundreds (post hoc 200; " in row and "over resampled inputs) |" in row


def test_the_aggregate_weighs_tasks_equally_as_shares_of_the_baselines_progress(tmp_path):
    """On task x (progress 500) the arm is 100 ahead, on y (progress 100) 10 behind: +0.2 and -0.1, mean +0.05,
    whatever the tasks' raw scales; its margin is MARGIN itself."""
    for env, base, offset, low in (("dmc:x-run", 500, 100, 0.0), ("dmc:y-run", 150, -10, 50.0)):
        for seed, d in enumerate((-2, -1, 0, 1, 2)):
            fake_run(tmp_path, env, "sac", seed, [base + d], random=[low])
            fake_run(tmp_path, env, "arm", seed, [base + offset + d], random=[low])
    fake_run(tmp_path, "dmc:z-run", "sac", 0, [1.0], random=[5.0])  # sac under random there: not aggregable.
    groups = load_groups(find_runs([str(tmp_path)]))
    envs = ["dmc:x-run", "dmc:y-run"]
    found = cmp.aggregate_comparison(groups, 1000, "arm", "sac", envs)
    assert found.verdict.difference == pytest.approx((100 / 500 - 10 / 100) / 2)
    assert found.verdict.margin == pytest.approx(MARGIN) and found.verdict.word == "ahead"
    assert cmp.aggregable(groups, 1000, "sac", [*envs, "dmc:z-run"]) == envs
    assert cmp.aggregate_comparison(groups, 1000, "arm", "sac", [*envs, "dmc:z-run"]) is None
    assert math.isfinite(found.verdict.low) and found.verdict.low < found.verdict.difference < found.verdict.high


def test_the_vectorised_welch_of_the_simulations_is_the_tables_welch_row_by_row():
    from eval.results.stats import welch, welch_rows

    rng = np.random.default_rng(3)
    a, b = rng.normal(0, 1, (4, 5)), rng.lognormal(0, 1, (4, 5))
    b[1] = 2.0  # A baseline with no spread: only the arm's variance counts.
    d, se, df = welch_rows(a, b)
    for k in range(4):
        assert (d[k], se[k], df[k]) == pytest.approx(welch(a[k], b[k]), rel=1e-12)
    assert df[1] == pytest.approx(4.0)  # Welch's df falls to the arm's own n - 1.
    assert welch(np.ones(3), np.ones(3))[2] == math.inf  # No spread at all: the normal's quantile.
    hand = (a[0].var(ddof=1) / 5 + b[0].var(ddof=1) / 5) ** 2 / (
        (a[0].var(ddof=1) / 5) ** 2 / 4 + (b[0].var(ddof=1) / 5) ** 2 / 4
    )
    assert df[0] == pytest.approx(hand)


def test_a_published_mean_with_its_spread_is_compared_two_sample_as_scipy_does():
    from scipy import stats as sp

    from eval.results.published import where
    from eval.results.stats import welch_summary

    ours = np.array([556.0, 300.0, 820.0, 410.0, 695.0])
    d, se, df = welch_summary(ours, 1103.0, 388.0, 10)
    t, _ = sp.ttest_ind_from_stats(ours.mean(), ours.std(ddof=1), 5, 1103.0, 388.0, 10, equal_var=False)
    assert d == pytest.approx(ours.mean() - 1103.0) and d / se == pytest.approx(t)
    said = where(ours, 1103.0, single=False, spread=388.0, seeds=10)
    assert said.startswith("ours below it: ours - theirs -547 [") and "(two-sample Welch)" in said, said
    assert where(ours, 1103.0, single=False) == "ours below it"  # Without its spread: a fixed point, one-sample.
