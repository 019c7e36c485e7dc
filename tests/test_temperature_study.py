"""The 2x2 temperature study's table and reading, from hand-made returns whose answers are known."""

import numpy as np
import pytest

from benchmarks.temperature_study import study
from eval.table import aggregate_difference

STEP = 100_000


def _seeds(*returns):
    return [{"seed": i, "steps": np.array([STEP]), "returns": np.array([r])} for i, r in enumerate(returns)]


def test_each_question_is_answered_by_its_pair_and_the_share_of_round_twos_gap():
    groups = {
        # walker: round 2's gap is 800; the learned alpha closes 400 of it (50%), and still trails sac.
        ("dmc:walker-walk", "sac"): _seeds(800, 810, 790, 805, 795),
        ("dmc:walker-walk", "sspg-fixed"): _seeds(0, 1, 2, 1, 1),
        ("dmc:walker-walk", "sspg"): _seeds(400, 410, 390, 405, 395),
        ("dmc:walker-walk", "sac-fixed"): _seeds(100, 110, 90, 105, 95),
        # cartpole: no gap in round 2 (sspg-fixed level with sac), so no share is given.
        ("dmc:cartpole-swingup", "sac"): _seeds(800, 900, 700, 850, 750),
        ("dmc:cartpole-swingup", "sspg-fixed"): _seeds(790, 910, 690, 860, 740),
        ("dmc:cartpole-swingup", "sspg"): _seeds(810, 890, 710, 840, 760),
        ("dmc:cartpole-swingup", "sac-fixed"): _seeds(820, 880, 720, 830, 770),
    }
    text = study(groups, STEP)
    walker = next(line for line in text.splitlines() if line.startswith("| dmc:walker-walk"))
    cells = [c.strip() for c in walker.split("|")[2:-1]]
    assert cells[0].startswith("-400.0") and cells[0].endswith("behind")  # (a) sspg - sac
    assert cells[1].startswith("-99.0") and cells[1].endswith("behind")  # (b) sspg-fixed - sac-fixed
    assert cells[2].startswith("+799.0") and cells[2].endswith("ahead")  # sac - sspg-fixed
    assert cells[3].startswith("+399.0") and cells[4] == "50%"  # (c) 399 of 799
    cartpole = next(line for line in text.splitlines() if line.startswith("| dmc:cartpole-swingup"))
    assert cartpole.rstrip().endswith("| - |")  # No gap, no share.
    assert "closes walker-walk 50%." in text
    assert (
        "With learned alpha, sspg is behind sac on walker-walk (-400); indistinguishable from sac on cartpole" in text
    )
    assert "over all 2 tasks, " in text
    assert "Arms not yet" not in text


SAC, SSPG_FIXED = _seeds(800, 810, 790, 805, 795), _seeds(10, 11, 12, 11, 11)  # Round 2's gap: 789.
# Whose round 2's gap was on a task, by how SAC at the same fixed alpha (and SAC) scored there.
WHOSE = [
    (
        "SAC at alpha 0.2 fails as SSPG does: the temperature's",
        SAC,
        _seeds(12, 14, 10, 13, 11),
        "on walker-walk (sac - sac-fixed +788; neither fixed-alpha arm learns), SAC with the same fixed alpha "
        "falls behind SAC as shipped too and (b) is not behind: there the gap is the fixed temperature's, not SSPG's.",
    ),
    (
        "SAC at alpha 0.2 learns: SSPG's own",
        SAC,
        _seeds(700, 710, 690, 705, 695),
        "on the tasks where SSPG with alpha fixed at 0.2 was behind sac: on walker-walk ((b) -689), SSPG is behind "
        "SAC at the same fixed alpha: there the gap is SSPG's own.",
    ),
    (
        "SAC and SAC at alpha 0.2 too spread to tell apart from either: not said",
        _seeds(400, 1000, 700, 900, 500),
        _seeds(0, 1000, 20, 900, 10),
        "on walker-walk, these intervals do not say.",
    ),
]


@pytest.mark.parametrize("sac,sac_fixed,said", [w[1:] for w in WHOSE], ids=[w[0] for w in WHOSE])
def test_whose_round_twos_gap_was_is_read_from_sac_at_the_same_fixed_alpha(sac, sac_fixed, said):
    walker = {"sac": sac, "sspg-fixed": SSPG_FIXED, "sac-fixed": sac_fixed, "sspg": sac}
    text = study({("dmc:walker-walk", arm): seeds for arm, seeds in walker.items()}, STEP)
    assert said in text
    cartpole = {"sac": SAC, "sspg-fixed": SAC, "sac-fixed": SAC, "sspg": SAC}  # No gap: no sentence.
    assert "Whose round 2's gap" not in study({("dmc:cartpole-swingup", a): s for a, s in cartpole.items()}, STEP)


def test_a_difference_between_two_arms_that_both_fail_is_marked():
    arms = {"sac": SAC, "sspg-fixed": _seeds(40, 45, 42, 44, 43), "sac-fixed": _seeds(1, 2, 3, 2, 2), "sspg": SAC}
    text = study({("dmc:cheetah-run", arm): seeds for arm, seeds in arms.items()}, STEP)
    row = next(line for line in text.splitlines() if line.startswith("| dmc:cheetah-run"))
    assert row.split("|")[3].strip().endswith(": ahead (neither learns: both under 50)")
    assert "sspg-fixed is ahead of sac-fixed on cheetah-run (+41, neither learns: both under 50)" in text
    assert "(a) learned" not in text and "neither learns: both under 50" not in row.split("|")[2]


def test_an_arm_still_running_leaves_its_questions_open_and_is_named():
    groups = {
        ("dmc:walker-walk", "sac"): _seeds(800, 810),
        ("dmc:walker-walk", "sspg-fixed"): _seeds(0, 1),
    }
    text = study(groups, STEP)
    assert "Arms not yet at 100000 steps on every task: sac-fixed, sspg." in text
    assert "No question of the study can be answered yet" in text


def test_the_aggregate_difference_is_the_mean_over_tasks_of_each_tasks_difference():
    a, b = np.array([10.0, 20.0]), np.array([0.0, 0.0])
    c, d = np.array([5.0, 5.0]), np.array([15.0, 15.0])
    point, low, high = aggregate_difference([(a, b), (c, d)], norm=10.0)
    assert point == (15.0 - 10.0) / 2 / 10.0
    assert low <= point <= high


def test_the_aggregate_difference_divides_each_task_by_its_own_normalising_score():
    a, b = np.array([10.0, 20.0]), np.array([0.0, 0.0])
    c, d = np.array([5.0, 5.0]), np.array([15.0, 15.0])
    point, low, high = aggregate_difference([(a, b), (c, d)], norm=[15.0, 5.0])
    assert point == pytest.approx((15.0 / 15.0 - 10.0 / 5.0) / 2)
    assert low <= point <= high
    with pytest.raises(ValueError, match="2 tasks but 1 normalising scores"):
        aggregate_difference([(a, b), (c, d)], norm=[15.0])


def _with(precision, *returns):
    return [{**s, "precision": precision} for s in _seeds(*returns)]


def test_a_difference_across_precisions_is_marked_in_the_table_and_the_reading():
    groups = {
        ("dmc:cartpole-swingup", "sspg-fixed"): _with("bfloat16", 800, 810, 790),
        ("dmc:cartpole-swingup", "sac-fixed"): _with("float32", 805, 815, 795),
        ("dmc:cartpole-swingup", "sspg"): _with("bfloat16", 800, 810, 790),
        ("dmc:cartpole-swingup", "sac"): _with("bfloat16", 800, 810, 790),
    }
    text = study(groups, STEP)
    row = next(line for line in text.splitlines() if line.startswith("| dmc:cartpole-swingup"))
    cells = [c.strip() for c in row.split("|")[2:-1]]
    assert cells[1].endswith("cannot tell apart (bfloat16 against float32)") and "against" not in cells[0]
    assert "sspg-fixed is indistinguishable from sac-fixed on cartpole-swingup (-5, bfloat16 against float32)" in text
    assert "compares cells that trained in different precisions" in text


CROSSED = {  # (b) crosses precisions: the control decides how it reads.
    ("dmc:cartpole-swingup", "sspg-fixed"): _with("bfloat16", 800, 810, 790),
    ("dmc:cartpole-swingup", "sac-fixed"): _with("float32", 805, 815, 795),
}


def test_the_precision_control_not_yet_run_leaves_crossed_differences_possibly_confounded():
    assert "not at 100000 steps yet: read these as possibly confounded" in study(CROSSED, STEP)


def test_a_precision_control_whose_interval_holds_zero_lets_crossed_differences_stand():
    groups = {
        **CROSSED,
        ("dmc:cartpole-swingup", "sac"): _with("bfloat16", 800, 820, 780, 810, 790),
        ("dmc:cartpole-swingup", "sac-float32"): _with("float32", 805, 815, 785, 800, 795),
    }
    text = study(groups, STEP)
    assert "The precision control on cartpole-swingup, `sac-float32 - sac` (float32 against bfloat16), is +0.0" in text
    assert "cannot tell apart: no effect of the precision alone is seen" in text
    assert "confounded" not in text


def test_a_precision_control_whose_interval_excludes_zero_marks_crossed_differences_confounded():
    groups = {
        **CROSSED,
        ("dmc:cartpole-swingup", "sac"): _with("bfloat16", 800, 810, 790),
        ("dmc:cartpole-swingup", "sac-float32"): _with("float32", 500, 510, 490),
    }
    text = study(groups, STEP)
    assert "is -300.0 [" in text and "]: behind: **the precision alone moves a result" in text
    assert "every cross-precision difference here is confounded" in text
