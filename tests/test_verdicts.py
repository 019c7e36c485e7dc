"""The margin rule, the seeds a study would need to decide, and steadiness, on constructed data with known answers."""

import math

import numpy as np
import pytest

from eval.plot import find_runs, load_groups
from eval.results import comparisons as cmp
from eval.results.verdicts import MARGIN, Verdict, margin_of, seeds_to_decide, verdict
from tests.fakes import fake_run


@pytest.mark.parametrize(
    "low, high, margin, word",
    [
        (1, 5, 10, "ahead"),  # Above zero.
        (-5, -1, 10, "behind"),  # Below zero, though inside the margin: the data show it worse.
        (-20, -12, 10, "behind"),
        (-8, 5, 10, "comparable"),  # Spans zero, above minus the margin: at most the margin worse.
        (-12, 5, 10, "undecided"),  # Spans both minus the margin and zero.
        (-10, 5, 10, "undecided"),  # On the margin's edge is not above it.
        (-8, 0, 10, "comparable"),
    ],
)
def test_the_margin_rule(low, high, margin, word):
    assert verdict(low, high, margin) == word


def test_a_margin_must_be_positive_and_is_a_tenth_of_the_baselines_size():
    with pytest.raises(ValueError, match="margin must be > 0"):
        verdict(-1, 1, 0)
    assert margin_of(556.0) == pytest.approx(55.6) and margin_of(-200.0) == pytest.approx(20.0)
    assert MARGIN == 0.10
    assert Verdict(-18.6, -285.4, 259.1, 55.6).shown() == "-19 [-285, +259]"


def _exact(mean: float, sd: float, n: int = 5) -> np.ndarray:
    """`n` values whose mean and sample standard deviation are exactly `mean` and `sd`."""
    z = np.arange(n, dtype=float) - (n - 1) / 2
    return mean + sd * z / z.std(ddof=1)


def test_seeds_to_decide_matches_the_normal_power_calculation():
    """Two arms of mean 100 and sd 10, margin 10: `comparable` needs the interval's low end above -10, which a
    study decides with 80% power at se <= 10 / (1.96 + 0.84), n >= 2 * 10^2 * (2.8 / 10)^2 = 15.7 seeds an arm."""
    a = b = _exact(100.0, 10.0)
    n = seeds_to_decide(a, b)
    assert 14 <= n <= 19, n
    wider = seeds_to_decide(_exact(100.0, 20.0), _exact(100.0, 20.0))  # Twice the spread: about 4x the seeds.
    assert 50 <= wider <= 80, wider
    assert seeds_to_decide(_exact(100.0, 1.0), _exact(100.0, 1.0)) == 5  # Already decided at 5.


def test_a_spread_far_wider_than_the_margin_is_not_decided_by_any_count_tried():
    """sd 300 against a margin of 10 would need about 2 * 300^2 * (2.8 / 10)^2, some 14,000 seeds an arm."""
    assert seeds_to_decide(_exact(100.0, 300.0), _exact(100.0, 300.0)) is None


def test_a_difference_at_minus_the_margin_is_decided_behind_by_enough_seeds():
    """The interval narrows around -10 until it lies below zero: behind, not forever undecided."""
    n = seeds_to_decide(_exact(90.0, 10.0), _exact(100.0, 10.0))
    assert n is not None and n < 20


def test_seeds_to_decide_needs_a_spread():
    with pytest.raises(ValueError, match="at least 2 seeds"):
        seeds_to_decide(np.array([1.0]), np.array([1.0, 2.0]))


def _runs(tmp_path, arm_returns: dict[str, list[list[float]]], env: str = "dmc:a-run"):
    """Runs of each arm, one a seed, each with its returns at 1000, 2000, ... steps."""
    for arm, seeds in arm_returns.items():
        for seed, returns in enumerate(seeds):
            fake_run(tmp_path, env, arm, seed, returns)
    return load_groups(find_runs([str(tmp_path)]))


def test_an_interval_inside_the_margin_is_comparable_and_one_straddling_it_undecided(tmp_path):
    sac = [[100 + d] for d in (-4, -2, 0, 2, 4)]
    close = [[99 + d] for d in (-4, -2, 0, 2, 4)]  # 1 below, interval about [-5, +3]: inside the margin of 10.
    spread = [[99 + 10 * d] for d in (-4, -2, 0, 2, 4)]  # 1 below, interval about [-25, +23]: straddles it.
    groups = _runs(tmp_path, {"sac": sac, "close": close, "spread": spread})
    near = cmp.comparison(groups, "dmc:a-run", "close", "sac", 1000)
    wide = cmp.comparison(groups, "dmc:a-run", "spread", "sac", 1000)
    assert near.verdict.word == "comparable" and near.verdict.margin == pytest.approx(10.0)
    assert wide.verdict.word == "undecided" and wide.to_decide is not None and wide.to_decide > 5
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


def test_an_undecided_row_says_how_many_seeds_would_decide_it(tmp_path):
    sac = [[100 + 10 * d] for d in (-4, -2, 0, 2, 4)]
    arm = [[99 + 10 * d] for d in (-4, -2, 0, 2, 4)]
    row = cmp.table([cmp.comparison(_runs(tmp_path, {"sac": sac, "arm": arm}), "dmc:a-run", "arm", "sac", 1000)])
    assert "| **undecided** | - | about " in row


@pytest.mark.parametrize(
    "words, tasks, claim",
    [
        (["ahead", "comparable"], 2, "holds"),
        (["ahead", "undecided"], 2, "undecided"),
        (["ahead", "behind"], 2, "fails"),
        (["behind"], 3, "fails"),  # One behind fails it whatever the rest will say.
        (["ahead"], 3, "not decided yet"),
    ],
)
def test_the_claim_holds_only_where_every_task_is_ahead_or_comparable(words, tasks, claim):
    bounds = {"ahead": (1, 2), "comparable": (-1, 1), "undecided": (-20, 1), "behind": (-3, -1)}
    rows = [cmp.Comparison("t", "a", "b", 1, Verdict(0, *bounds[w], 10), (5, 5)) for w in words]
    assert cmp.claim(rows, tasks) == claim


def test_the_aggregate_divides_each_tasks_difference_by_its_own_normaliser(tmp_path):
    """On task x the arm is 100 ahead, on y 100 behind: normalised by (1000, 100) it is behind over both,
    by (100, 1000) ahead; its margin is a tenth of the baseline's mean normalised score."""
    for env, offset in (("dmc:x-run", 100), ("dmc:y-run", -100)):
        for seed, d in enumerate((-2, -1, 0, 1, 2)):
            fake_run(tmp_path, env, "sac", seed, [500 + d])
            fake_run(tmp_path, env, "arm", seed, [500 + offset + d])
    groups = load_groups(find_runs([str(tmp_path)]))
    envs = ["dmc:x-run", "dmc:y-run"]
    behind = cmp.aggregate_comparison(groups, 1000, "arm", "sac", {"dmc:x-run": 1000, "dmc:y-run": 100}, envs)
    ahead = cmp.aggregate_comparison(groups, 1000, "arm", "sac", {"dmc:x-run": 100, "dmc:y-run": 1000}, envs)
    assert behind.verdict.word == "behind" and ahead.verdict.word == "ahead"
    assert behind.verdict.difference == pytest.approx((0.1 - 1.0) / 2)
    assert behind.verdict.margin == pytest.approx(MARGIN * (0.5 + 5.0) / 2)
    assert cmp.aggregate_comparison(groups, 1000, "arm", "sac", {"dmc:x-run": 1, "dmc:y-run": 1}, [*envs, "z"]) is None
    assert math.isclose(ahead.verdict.difference, -behind.verdict.difference)
