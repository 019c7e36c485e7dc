"""The Gymnasium table's reading, from small hand-written logs: the paper's claim per arm, and the paper's metric."""

import json
import os

import numpy as np
import pytest

from benchmarks.gym_claim import (
    aggregate_claim,
    behind_reasons,
    claim,
    default_against_paper,
    last_training_returns,
    training_reading,
    training_table,
)
from benchmarks.learner_stats import LearnerStats, learner_stats
from eval.plot import agent_label, find_runs, load_groups
from eval.table import Published, load_reference, reading

TASKS = ("gym:Hopper-v5", "gym:Ant-v5")


def _run(root, env, arm, seed, final, train_rows=()):
    """A run of `arm` (a plain agent, or `<agent>-<x>` as a sweep arm labels it) evaluating `final` at 300k."""
    name = arm.split("-")[0]
    run = root / env.replace(":", "_") / arm / f"seed{seed}"
    os.makedirs(run / "metrics")
    config = {"env": env, "agent": {"name": name}, "variant": "" if arm == name else arm, "seed": seed}
    (run / "config.json").write_text(json.dumps(config))
    (run / "metrics" / "eval.csv").write_text(f"step,eval_return_mean\n100000,{final / 2}\n300000,{final}\n")
    rows = "".join(f"{step},{ret}\n" for step, ret in train_rows)
    (run / "metrics" / "train.csv").write_text("step,episode_return\n" + rows)


def _groups(root):
    return load_groups(find_runs([str(root)]))


# sspg's and sspg-fixed's returns per task against sac's (1000, 1010, 990): what the claim sentence says.
CLAIMS = [
    ({"gym:Hopper-v5": 3000, "gym:Ant-v5": 1000}, "sspg the paper's claim holds here: it is ahead of or"),
    (
        {"gym:Hopper-v5": 3000, "gym:Ant-v5": 100},
        "sspg the paper's claim does not hold here: it is behind sac on Ant-v5",
    ),
    (
        {"gym:Hopper-v5": 1000},
        "sspg the claim is not decided yet: 1 of the 2 tasks have a verdict so far, and it is behind sac on none "
        "of them (Hopper-v5)",
    ),
]


@pytest.mark.parametrize("sspg,expected", CLAIMS)
def test_the_claim_holds_for_an_arm_behind_on_no_task_and_waits_for_every_task(tmp_path, sspg, expected):
    for env in TASKS:
        for seed, offset in enumerate((0, 10, -10)):
            _run(tmp_path, env, "sac", seed, 1000 + offset)
            if env in sspg:
                _run(tmp_path, env, "sspg", seed, sspg[env] + offset)
    text = claim(_groups(tmp_path), 300_000, len(TASKS))
    assert text.startswith("For " + expected), text
    assert "sspg-fixed" not in text  # An arm with no runs says nothing.


# Each task's normalising score, and the verdict over both tasks of sspg (+2000 on Hopper, -100 on Ant) against sac.
AGGREGATES = [
    ({"gym:Hopper-v5": 1000, "gym:Ant-v5": 10000}, "sspg is ahead of sac (+0.995 ["),  # (2 - 0.01) / 2.
    ({"gym:Hopper-v5": 100000, "gym:Ant-v5": 10}, "sspg is behind sac (-4.990 ["),  # (0.02 - 10) / 2.
]


@pytest.mark.parametrize("normalise,expected", AGGREGATES)
def test_the_claim_over_all_tasks_divides_each_tasks_difference_by_its_own_score(tmp_path, normalise, expected):
    for seed, offset in enumerate((0, 10, -10)):
        for env, sspg in (("gym:Hopper-v5", 3000), ("gym:Ant-v5", 900)):
            _run(tmp_path, env, "sac", seed, 1000 + offset)
            _run(tmp_path, env, "sspg", seed, sspg + offset)
        _run(tmp_path, "gym:Hopper-v5", "sspg-fixed", seed, 5000 + offset)  # On one task of two: no verdict.
    text = aggregate_claim(_groups(tmp_path), 300_000, normalise, len(TASKS))
    assert text.startswith("Over all 2 tasks") and expected in text, text
    assert "sspg-fixed" not in text
    assert aggregate_claim(_groups(tmp_path), 300_000, normalise, 3) == ""  # A task with no runs yet: no verdict.


def test_the_reading_of_several_budgets_gives_the_verdicts_of_the_largest_only(tmp_path):
    """At 100k sspg's mean (1500) is ahead of sac's (500); at 300k (3000 against 1000) too, by another margin."""
    for seed, offset in enumerate((0, 10, -10)):
        _run(tmp_path, "gym:Hopper-v5", "sac", seed, 1000 + offset)
        _run(tmp_path, "gym:Hopper-v5", "sspg", seed, 3000 + offset)
    text = reading(_groups(tmp_path), [300_000], "sac")
    assert text.startswith("At 300000 steps,") and "Hopper-v5 (+2000)" in text and "+1000" not in text


def test_the_last_training_episode_counts_seeds_that_reached_the_budget_beside_the_paper(tmp_path):
    _run(tmp_path, "gym:Hopper-v5", "sspg", 0, 1, [(299_500, 3000.0), (300_400, 9999.0)])  # The row past it: out.
    _run(tmp_path, "gym:Hopper-v5", "sspg", 1, 1, [(299_800, 3400.0)])
    _run(tmp_path, "gym:Hopper-v5", "sspg", 2, 1, [(150_000, 500.0)])  # Short of the budget: left out.
    _run(tmp_path, "gym:Hopper-v5", "sac", 0, 1, [(300_000, 2000.0)])
    scores = last_training_returns(find_runs([str(tmp_path)]), 300_000, agent_label)
    np.testing.assert_array_equal(np.sort(scores["gym:Hopper-v5"]["sspg"]), [3000.0, 3400.0])
    paper = load_reference("benchmarks/gym300k_reference.json").training[0]
    assert paper.step is None and paper.scores["gym:Hopper-v5"] == (3555.4, 22.7)  # Table 1, Gym v2.
    table = training_table(scores, paper, ["sspg", "sspg-fixed", "sac"])
    assert "| gym:Hopper-v5 | 3555 ± 23 | 3200 ± 200 (2) | - | 2000 ± 0 (1) |" in table


def test_a_training_figure_without_a_step_is_read_and_an_evaluation_figure_must_have_one(tmp_path):
    from eval.plot import RunError

    path = tmp_path / "ref.json"
    path.write_text(json.dumps({"published_training": [{"agent": "p", "source": "s", "scores": {"gym:Ant-v5": 1}}]}))
    assert load_reference(str(path)).training == (Published("p", "s", None, {"gym:Ant-v5": (1.0, None)}),)
    path.write_text(json.dumps({"published": [{"agent": "p", "source": "s", "scores": {"gym:Ant-v5": 1}}]}))
    with pytest.raises(RunError, match="is not a reference file"):
        load_reference(str(path))


def _learner_run(root, env, arm, seed, final, agent, **row):
    """A run as `_run`'s, whose train.csv's last row at 300k holds learner metrics `row`."""
    _run(root, env, arm, seed, final)
    run = root / env.replace(":", "_") / arm / f"seed{seed}"
    config = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps({**config, "agent": {**config["agent"], **agent}}))
    keys = ["step", "episode_return", *row]
    values = [299_900, final, *row.values()]
    (run / "metrics" / "train.csv").write_text(",".join(keys) + "\n" + ",".join(map(str, values)) + "\n")


def test_an_arm_behind_sac_is_said_per_task_with_what_its_learner_logs_against_sacs(tmp_path):
    sac = {"tune_alpha": True, "target_entropy": None}
    fixed = {"tune_alpha": False, "alpha": 0.2}
    for seed, offset in enumerate((0, 10, -10)):
        common = {"log_std_at_max": 0.0, "mu_abs_max": 2.0}
        _learner_run(
            tmp_path, "gym:Hopper-v5", "sac", seed, 3000 + offset, sac, alpha=0.02, entropy=-2.5, q=250, **common
        )
        _learner_run(
            tmp_path, "gym:Hopper-v5", "sspg", seed, 3000 + offset, sac, alpha=0.03, entropy=-2.9, q=240, **common
        )
        _learner_run(
            tmp_path, "gym:Hopper-v5", "sspg-fixed", seed, 1000 + offset, fixed, alpha=0.2, entropy=1.5, q=90, **common
        )
    stats = learner_stats([str(tmp_path)], 300_000)
    assert stats["gym:Hopper-v5", "sac"].target == -3.0  # -|A|: Hopper has three actuators.
    assert stats["gym:Hopper-v5", "sspg-fixed"].target is None and stats["gym:Hopper-v5", "sac"].seeds == 3
    text = behind_reasons(_groups(tmp_path), stats, 300_000)
    assert text == (
        "On Hopper-v5, sspg-fixed is behind sac by 2000: its temperature holds it nearer random than sac's; alpha "
        "0.2 fixed against sac's 0.02 learned, entropy 1.50 against -2.50 (target -3), log-std at bound 0.00 "
        "against 0.00, Q 90 against 250."
    )  # sspg is level with sac: no sentence.


def _stats(**fields):
    base = dict(seeds=5, action_dims=3, alpha=0.05, entropy=-2.0, q=100.0, log_std_at_max=0.0, mu_abs_max=2.0)
    return LearnerStats(**{**base, **fields}, target=-3.0, gaussian=False)


WHY = [  # The arm's learner against sac's (alpha 0.05, entropy -2, Q 100): the lead clause.
    (_stats(alpha=0.2, entropy=0.0), "its temperature holds it nearer random than sac's"),
    (_stats(alpha=0.2, entropy=-1.8), "none of alpha, entropy, log-std or Q sets it apart from sac"),  # Not random.
    (_stats(log_std_at_max=0.8), "its log-std sits at its upper bound"),
    (_stats(q=30.0), "its Q is on another scale (0.3x sac's)"),
    (_stats(q=250.0), "its Q is on another scale (2.5x sac's)"),
    (_stats(q=150.0), "none of alpha, entropy, log-std or Q sets it apart from sac"),
]


@pytest.mark.parametrize("ours,lead", WHY)
def test_the_lead_clause_names_the_first_statistic_that_sets_an_arm_apart(ours, lead):
    from benchmarks.gym_claim import _why

    assert _why(ours, _stats()) == lead


def _entropy_stats(entropy: float) -> LearnerStats:
    return LearnerStats(3, 8, 0.2, entropy, 100.0, 0.0, 2.0, None, False)


def test_the_paper_metric_is_read_by_the_same_interval_and_says_where_it_differs_from_evaluation(tmp_path):
    """On Ant sspg-fixed evaluates ahead (2000 against 1000) but trains behind (its samples: 100 against 700)."""
    for seed, offset in enumerate((0, 10, -10)):
        for env, sac, fixed in (("gym:Ant-v5", 700, 100), ("gym:Hopper-v5", 1000, 1005)):
            _run(tmp_path, env, "sac", seed, 1000 + offset, [(299_900, sac + offset)])
            _run(tmp_path, env, "sspg-fixed", seed, 2000 + offset, [(299_900, fixed + offset)])
    returns = last_training_returns(find_runs([str(tmp_path)]), 300_000, agent_label)
    stats = {("gym:Ant-v5", "sspg-fixed"): _entropy_stats(3.1), ("gym:Ant-v5", "sac"): _entropy_stats(-8.0)}
    text = training_reading(returns, _groups(tmp_path), stats, 300_000, len(TASKS))
    assert text.startswith(
        "Read as the evaluations are (the 95% interval of its mean over seeds minus sac's), sspg-fixed is behind "
        "on Ant-v5 (-600: 100 against 700) and indistinguishable from it on Hopper-v5 (+5)."
    ), text
    assert (
        "On Ant-v5 it differs from the evaluation's verdict (ahead, +1000): its policy's entropy is 3.10 against "
        "sac's -8.00 (uniform 5.55)" in text
    )
    assert "On Hopper-v5 it differs from the evaluation's verdict (ahead, +1000). On" in text  # No learner logs.
    assert text.endswith(
        "On the paper's metric, for sspg-fixed the paper's claim does not hold here: it is behind sac on Ant-v5."
    )
    assert "For sspg " not in text and "sspg is" not in text  # An arm with no runs says nothing.


def test_the_default_is_held_against_the_papers_setting_per_task_with_both_temperatures_where_they_differ(tmp_path):
    """On Hopper sspg (learned alpha) evaluates behind sspg-fixed (1000 against 3000); on Ant level (1000, 1005)."""
    learned = {"tune_alpha": True, "target_entropy": None}
    fixed = {"tune_alpha": False, "alpha": 0.2}
    common = {"q": 100, "log_std_at_max": 0.0, "mu_abs_max": 2.0}
    for seed, offset in enumerate((0, 10, -10)):
        for env, ours, paper in (("gym:Hopper-v5", 1000, 3000), ("gym:Ant-v5", 1000, 1005)):
            _learner_run(tmp_path, env, "sspg", seed, ours + offset, learned, alpha=0.05, entropy=-3.0, **common)
            _learner_run(tmp_path, env, "sspg-fixed", seed, paper + offset, fixed, alpha=0.2, entropy=1.5, **common)
    groups = _groups(tmp_path)
    text = default_against_paper(groups, learner_stats([str(tmp_path)], 300_000), 300_000)
    assert text == (
        "Our default against the paper's setting, by the same intervals (sspg's mean evaluation return minus "
        "sspg-fixed's at 300000 steps): sspg is behind on Hopper-v5 (-2000) and indistinguishable from it on "
        "Ant-v5 (-5). Where they differ, on Hopper-v5 its alpha ends at 0.05 with entropy -3.00 (target -3), "
        "against sspg-fixed's 0.2 with 1.50."
    ), text
    assert default_against_paper(groups, {}, 300_000, paper="sac") == ""  # No sac runs: nothing to say.
