"""The studies' own readings on constructed runs: the six-task claim, its normalisers, and the precision controls."""

import pytest

from eval.plot import find_runs, load_groups
from eval.results import comparisons as cmp
from eval.results.studies import dmc100k, gym
from tests.fakes import fake_run


def _groups(tmp_path, cells: dict[tuple[str, str], list[float]], step=1000, random: dict | None = None):
    """Runs of `cells`, one a seed; each with a random-phase episode of `random[env]` (0 unless given)."""
    for (env, arm), values in cells.items():
        for seed, value in enumerate(values):
            fake_run(tmp_path, env, arm, seed, [value], every=step, random=[(random or {}).get(env, 0.0)])
    return load_groups(find_runs([str(tmp_path)]))


def test_no_published_figure_enters_a_margin_or_the_aggregate_only_the_random_policys_return(tmp_path):
    groups = _groups(
        tmp_path,
        {
            ("gym:Hopper-v5", "sac"): [500, 510, 520],
            ("gym:Hopper-v5", "sspg"): [500, 510, 520],
            ("gym:Reacher-v5", "sac"): [-6.0, -5.0, -4.0],
            ("gym:Reacher-v5", "sspg"): [-4.0, -3.0, -2.0],
        },
        random={"gym:Hopper-v5": 10.0, "gym:Reacher-v5": -45.0},
    )
    reacher = cmp.comparison(groups, "gym:Reacher-v5", "sspg", "sac", 1000)
    assert reacher.verdict.margin == pytest.approx(0.1 * (-5.0 + 45.0))  # A tenth of sac's progress: 4, not 0.5.
    over = gym._aggregate(groups, 1000, ("sspg", "sac"))
    assert over.env == "all 2 tasks (Hopper-v5, Reacher-v5)"
    assert over.verdict.difference == pytest.approx((0 / 500 + 2.0 / 40.0) / 2)


def test_the_random_policys_return_is_read_from_the_episodes_before_start_steps(tmp_path):
    import json

    for seed, returns in enumerate([(-40.0, -44.0, -5.0), (-42.0, -46.0, -4.0)]):
        run = fake_run(tmp_path, "gym:Reacher-v5", "sac", seed, [-5.0])
        config = json.loads((run / "config.json").read_text())
        (run / "config.json").write_text(json.dumps({**config, "start_steps": 100}))
        rows = "".join(f"{step},{i + 1},{r}\n" for i, (step, r) in enumerate(zip((50, 100, 150), returns)))
        (run / "metrics" / "train.csv").write_text("step,episode,episode_return\n" + rows)
    groups = load_groups(find_runs([str(tmp_path)]))
    assert cmp.floor(groups, "gym:Reacher-v5") == pytest.approx(-43.0)


def _claim(groups, step=1000):
    rows = {p: [r for e in gym.PAPER_TASKS if (r := cmp.comparison(groups, e, *p, step))] for p in gym.PAIRS.values()}
    overall = {p: r for p in gym.PAIRS.values() if (r := gym._aggregate(groups, step, p))}
    finished = frozenset(key for key, seeds in groups.items() if seeds)
    table = gym.claim_table(groups, step, rows, overall, finished)
    return {line.split(" | ")[0]: line for line in table.splitlines() if line.startswith("| sspg")}, table


def test_the_claim_table_reads_each_pair_at_one_temperature_rule_and_says_what_the_design_can_show(tmp_path):
    near = [500, 501, 502, 503, 504]
    cells = {}
    for env in gym.PAPER_TASKS:
        cells[(env, "sac")] = cells[(env, "sspg")] = near  # Level everywhere, tight: comparable, so it holds.
        cells[(env, "sac-fixed")] = near
        cells[(env, "sspg-fixed")] = [v - 200 for v in near] if env == "gym:Ant-v5" else near  # Far behind on Ant.
    lines, table = _claim(_groups(tmp_path, cells))
    assert "| **holds** |" in lines["| sspg - sac (our defaults' pair)"]
    paper = lines["| sspg-fixed - sac-fixed (the paper's pair)"]
    assert "| **fails** |" in paper and "| behind |" in paper
    assert "Holm rejects 'no worse than the margin' on Ant-v5" in table
    assert "What this design can show" in table and "% holds" in table
    assert "sspg-fixed - sac " not in table  # The pair across temperature rules enters no claim.


def test_a_pair_missing_a_task_is_not_shown_and_waits_on_the_baseline_where_only_it_is_missing(tmp_path):
    near = [500, 505, 510, 515, 520]
    cells = {(e, a): near for e in gym.PAPER_TASKS[:5] for a in ("sac", "sspg")}
    cells[(gym.PAPER_TASKS[5], "sspg")] = near  # Humanoid: the arm ran it, sac has not yet.
    lines, _ = _claim(_groups(tmp_path, cells))
    row = lines["| sspg - sac (our defaults' pair)"]
    assert "| no sac cells yet | **not shown** |" in row
    assert "all 5 tasks (Ant-v5, Hopper-v5, Reacher-v5, Swimmer-v5, Walker2d-v5)" in row or "over" not in row
    assert lines["| sspg-fixed - sac-fixed (the paper's pair)"].count("no cells") == 6


def test_the_aggregate_is_marked_unsteady_where_an_evaluation_before_the_budget_reads_otherwise(tmp_path):
    level, wide = [500, 501, 502, 503, 504], [100, 900, 300, 700, 500]
    for env in gym.PAPER_TASKS:
        for seed in range(5):
            fake_run(tmp_path, env, "sac", seed, [level[seed]] * 3, random=[0.0])
            # Level at 1k and at the budget (3k), far apart at 2k: comparable at 3k, undecided at 2k.
            fake_run(tmp_path, env, "sspg", seed, [level[seed], wide[seed], level[seed]], random=[0.0])
    lines, _ = _claim(load_groups(find_runs([str(tmp_path)])), step=3000)
    aggregate = lines["| sspg - sac (our defaults' pair)"].split(" | ")[-1]
    assert aggregate.startswith("comparable (unsteady) (+0.000 ["), aggregate


@pytest.mark.parametrize(
    "eager, said",
    [
        (None, "has not run yet"),
        ([830, 831, 832, 833, 834], "Precision alone is comparable"),
        ([600, 601, 602, 603, 604], "are confounded"),
        ([950, 951, 952, 953, 954], "are confounded"),  # float32 ahead of bfloat16 is an effect of precision too.
    ],
)
def test_the_precision_controls_reading_follows_the_clean_control(tmp_path, eager, said):
    env = dmc100k.CONTROL_TASK
    cells = {(env, "sac"): [830, 831, 832, 833, 834], (env, "sac-float32"): [829, 831, 833, 835, 837]}
    if eager is not None:
        cells[(env, "sac-float32-eager")] = eager
    groups = _groups(tmp_path, cells)
    rows = [r for _, a, b in dmc100k.CONTROLS if (r := cmp.comparison(groups, env, a, b, 1000))]
    assert said in dmc100k._controls(rows)


@pytest.mark.parametrize(
    "walker, said",
    [
        (None, "its Walker2d-v5 cell has not reached 100k yet; until it does, one task's finding, not a cause."),
        ([900, 910, 920, 930, 940], "on Walker2d-v5 **ahead**"),
        ([500, 505, 510, 515, 520], "Not ahead on both tasks: not shown to be a cause of the gap."),
    ],
)
def test_an_arm_ahead_on_hopper_is_called_a_cause_only_once_walker2d_agrees(tmp_path, walker, said):
    from eval.results.reference import Published
    from eval.results.studies import sac_parity

    step = sac_parity.STEP
    cells = {
        ("gym:Hopper-v5", "sac"): [500, 505, 510, 515, 520],
        ("gym:Hopper-v5", "sac-no-warmup-updates"): [1200, 1210, 1220, 1230, 1240],
        ("gym:Walker2d-v5", "sac"): [500, 505, 510, 515, 520],
    }
    if walker:
        cells[("gym:Walker2d-v5", "sac-no-warmup-updates")] = walker
    groups = _groups(tmp_path, cells, step=step)
    hopper = cmp.comparison(groups, "gym:Hopper-v5", "sac-no-warmup-updates", "sac", step)
    second = cmp.comparison(groups, "gym:Walker2d-v5", "sac-no-warmup-updates", "sac", step)
    simba = Published("sac v4", "SimbaV2", step, {"gym:Hopper-v5": (1103.0, None), "gym:Walker2d-v5": (690.0, None)})
    text = sac_parity._second_task(hopper, second, simba, groups)
    assert said in text
    assert ("explains at least part of the gap" in text) == (walker is not None and walker[0] > 800)
    if walker:  # Each task's mean beside SimbaV2's figure.
        assert "Hopper-v5 1220 against 1103 (ours above it)" in text and "Walker2d-v5" in text


@pytest.mark.parametrize(
    "walker, said",
    [
        ([1000, 1005, 1010, 1015, 1020], "it reaches SB3's SAC by the margin on both tasks"),
        ([500, 505, 510, 515, 520], "it still falls short of SB3's SAC"),
        ([300, 1700, 500, 1500, 1000], "five seeds cannot decide"),
    ],
)
def test_the_arm_ahead_on_both_tasks_is_read_against_sb3_by_the_margin(tmp_path, walker, said):
    from eval.results.studies import sac_parity

    step, arm = sac_parity.STEP, "sac-no-warmup-updates"
    level = [1000, 1005, 1010, 1015, 1020]
    cells = {("gym:Hopper-v5", arm): level, ("gym:Hopper-v5", "sb3-sac"): level}
    cells |= {("gym:Walker2d-v5", arm): walker, ("gym:Walker2d-v5", "sb3-sac"): level}
    groups = _groups(tmp_path, cells, step=step)
    rows = [cmp.comparison(groups, e, arm, "sb3-sac", step) for e in sac_parity.PEER_TASKS]
    text = sac_parity._against_peer(rows)
    assert said in text and "Hopper-v5 **comparable**" in text
    assert text.startswith("- `sac-no-warmup-updates` against `sb3-sac` (asked after it was ahead on both)")


@pytest.mark.parametrize(
    "v4, said",
    [
        ([600, 650, 700, 750, 800], "ours below it: ours - theirs -403 [-686, -120] (two-sample Welch), on v4 too, so"),
        (
            [700, 1000, 1300, 1100, 1400],
            "cannot tell apart: ours - theirs -3 [-384, +378] (two-sample Welch), so on v4",
        ),
        ([1500, 1510, 1520, 1530, 1540], "ours above it: ours - theirs +417 [+139, +695] (two-sample Welch), on v4"),
    ],
)
def test_hopper_v4_is_read_against_simbav2s_ten_seeds_two_sample(v4, said):
    import numpy as np

    from eval.results.reference import Published
    from eval.results.studies import sac_parity

    spread = "sample std over its 10 seeds (ddof 1)"
    simba = Published("sac v4", "SimbaV2", sac_parity.STEP, {"gym:Hopper-v5": (1103.0, 388.0)}, spread, seeds=10)
    text = sac_parity._v4_line(np.array(v4, float), simba, np.array([500.0, 510, 520, 530, 540]))
    assert said in text and "1103 ± 388 (10 seeds, sample std" in text and "our `sac` on v4 minus on v5" in text, text
    assert sac_parity._v4_line(np.array([]), simba) == "The Hopper-v4 cell has not reached 100k yet.\n"
    fixed = Published("sac v4", "SimbaV2", sac_parity.STEP, {"gym:Hopper-v5": (1103.0, None)})  # No spread given:
    below = np.array([600.0, 650, 700, 750, 800])  # a fixed point, held against our mean's interval.
    assert "SimbaV2's v4 SAC 1103; ours below it, on v4 too" in sac_parity._v4_line(below, fixed)


@pytest.mark.parametrize("control", [True, False])
def test_the_dmc_headline_says_which_rows_cross_precisions_and_what_the_clean_control_found(control):
    import numpy as np

    level = np.array([830.0, 831, 832, 833, 834])
    same = cmp.row("dmc:walker-walk", "sspg", "sac", 1000, level, level)
    across = cmp.row(
        "dmc:walker-walk", "sac-fixed", "sac", 1000, level - 300, level, precisions=("float32", "bfloat16")
    )
    overall = [
        cmp.row("all", "sspg", "sac", 1000, level, level),
        cmp.row("all", "sac-fixed", "sac", 1000, level, level),
    ]
    eager = cmp.row(
        dmc100k.CONTROL_TASK, "sac-float32-eager", "sac", 1000, level, level, precisions=("float32", "bfloat16")
    )
    text = dmc100k._headline(overall, [same, across], [eager] if control else [])
    said = "precision alone, on cartpole-swingup (the one control), is **comparable**"
    assert "`sac-fixed` against `sac` crosses precisions" in text and "`sspg`" not in text.split("\n\n")[-1]
    assert (said in text) == control and ("has not run yet" in text) != control
    assert "crosses precisions" not in dmc100k._headline(overall[:1], [same], [eager])


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_tables_aggregate_leaves_an_unscored_task_out(tmp_path):
    from eval.results.reference import Reference
    from eval.results.tables import tables

    level = [500, 510, 520, 530, 540]
    cells = {(e, a): level for e in ("gym:Hopper-v5", "gym:Walker2d-v5") for a in ("sac", "sspg")}
    groups = _groups(tmp_path, {**cells, ("gym:Reacher-v5", "sspg"): [-5.0, -4.0, -6.0, -5.0, -4.5]})
    text = tables(groups, [1000], Reference({"gym:Hopper-v5": 2160.0, "gym:Walker2d-v5": 2470.0}, ()))
    assert "Aggregate over 2 tasks" in text and "| sac | 2 x 5 |" in text
    assert "Left out of the aggregate: the reference has no normalising score for gym:Reacher-v5." in text


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_tables_aggregate_leaves_out_a_task_some_agents_have_not_run_rather_than_those_agents(tmp_path):
    from eval.results.reference import Reference
    from eval.results.tables import tables

    level = [500, 510, 520, 530, 540]
    cells = {(e, a): level for e in ("gym:Hopper-v5", "gym:Walker2d-v5") for a in ("sac", "sspg", "sspg-fixed")}
    groups = _groups(tmp_path, {**cells, ("gym:Humanoid-v5", "sspg"): level})
    scores = {"gym:Hopper-v5": 2160.0, "gym:Walker2d-v5": 2470.0, "gym:Humanoid-v5": 3015.0}
    text = tables(groups, [1000], Reference(scores, ()))
    assert "Aggregate over 2 tasks" in text and "| sspg-fixed | 2 x 5 |" in text and "| sac | 2 x 5 |" in text
    assert "Left out of the aggregate: gym:Humanoid-v5 (some agents have not run it yet)." in text
    assert "Not in the aggregate" not in text


def test_the_cost_table_is_read_from_the_cells_records_with_a_rule_of_thumb_for_planning(tmp_path):
    import json

    from eval.results.page import costs_table
    from launch.sweeping.grid import Cell

    cells = []
    layouts = [("CPU A", 1, 2, 7200.0), ("CPU A", 1, 2, 9000.0), ("CPU A", 1, 2, 5400.0), ("CPU B", 2, 1, 3600.0)]
    for seed, (cpu, threads, concurrent, seconds) in enumerate(layouts):
        run = fake_run(tmp_path, "gym:Hopper-v5", "sac", seed, [1.0], every=1000)
        record = {"steps": 1000, "run_seconds": seconds, "cpu": cpu, "threads": threads, "concurrent": concurrent}
        (run / "cell.json").write_text(json.dumps(record))
        cells.append(Cell("gym:Hopper-v5", "sac", (seed,), str(run), {"num_steps": 1000}))
    cells.append(Cell("gym:Hopper-v5", "sac", (9,), str(tmp_path / "not-run"), {"num_steps": 1000}))
    said = costs_table(cells)
    assert "| CPU A | 1 | 2 | 3 | 2.0 | 0.1 |" in said, said  # The median of 2.0, 2.5 and 1.5 hours.
    assert "| CPU B | 2 | 1 | 1 | 1.0 | 0.3 |" in said, said
    assert "For planning: about 2.0 h a cell on CPU A, 1 thread a cell, 2 at once (the median of that row's 3" in said


@pytest.mark.parametrize(
    "name",
    ["dmc100k", "dmc100k_field", "dmc100k_official", "gym100k", "gym100k_field", "gym300k", "sac_parity", "smoke"],
)
def test_a_sweep_file_describes_its_study_in_at_most_20_lines_and_holds_no_measured_cost(name):
    """Question, arms, protocol and command; what its cells cost is data (`cell.json`), tabled on its page."""
    import ast
    import os
    import re

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "sweeps", f"{name}.py")
    with open(path) as f:
        doc = ast.get_docstring(ast.parse(f.read())) or ""
    assert len(doc.splitlines()) <= 20, len(doc.splitlines())
    assert f"--sweep=sweeps/{name}.py" in doc
    costs = re.findall(r"\d[\d.]* ?(?:h|hours?|s|seconds|ms|minutes?|steps a second)\b(?! steps)", doc)
    assert not costs, costs


def test_the_change_between_two_studies_is_described_with_its_interval_and_no_verdict(tmp_path):
    from eval.results.change import change_table

    for seed, (old, new) in enumerate([(500.0, 900.0), (520.0, 950.0), (480.0, 1010.0)]):
        fake_run(tmp_path / "old", "gym:Hopper-v5", "sac", seed, [old], every=1000)
        fake_run(tmp_path / "new", "gym:Hopper-v5", "sac", seed + 5, [new], every=1000)
    fake_run(tmp_path / "new", "gym:Ant-v5", "sac", 5, [1.0], every=1000)  # One study only: no row.
    old, new = (load_groups(find_runs([str(tmp_path / s)])) for s in ("old", "new"))
    said = change_table(old, new, 1000, ("sspg", "sac"), "gym100k", "gym100k_field")
    assert "| gym:Hopper-v5 | sac | 500 ± 20 (3) | 953 ± 55 (3) | +453 [" in said, said
    assert "Ant" not in said and "no verdict" in said
    for word in ("ahead", "behind", "comparable", "undecided"):
        assert word not in said
    assert "No task has both" in change_table(old, {}, 1000, ("sac",), "a", "b")


@pytest.mark.parametrize(
    "old, new, said",
    [
        ((500.0, 520.0, 480.0), (900.0, 950.0, 1010.0), "| 500 ± 20 (3) | 953 ± 55 (3) | +453 ["),
        # Reacher's scale: whole numbers would read -4 ± 0 against -4 ± 0, a change of +0. Welch: se 0.183 on 2.4
        # degrees of freedom, t 3.9.
        ((-4.3, -4.0, -3.7), (-3.6, -3.5, -3.4), "| -4.0 ± 0.3 (3) | -3.5 ± 0.1 (3) | +0.5 [-0.2, +1.2] |"),
        ((0.30, 0.25, 0.20), (0.50, 0.55, 0.60), "| 0.25 ± 0.05 (3) | 0.55 ± 0.05 (3) | +0.30 [+0.19, +0.41] |"),
    ],
    ids=["hundreds", "units", "tenths"],
)
def test_the_change_table_writes_returns_at_decimals_that_keep_two_digits(tmp_path, old, new, said):
    from eval.results.change import change_table

    for seed, (a, b) in enumerate(zip(old, new)):
        fake_run(tmp_path / "old", "gym:Reacher-v5", "sac", seed, [a], every=1000)
        fake_run(tmp_path / "new", "gym:Reacher-v5", "sac", seed + 5, [b], every=1000)
    old, new = (load_groups(find_runs([str(tmp_path / s)])) for s in ("old", "new"))
    assert said in change_table(old, new, 1000, ("sac",), "a", "b")


def test_a_replication_is_read_on_each_studys_seeds_and_on_both_together_with_no_verdict(tmp_path):
    from eval.results.change import replication_table

    for seed, (first, second, before) in enumerate(
        [(1000.0, 1150.0, 500.0), (1100.0, 1050.0, 550.0), (1200.0, 1250.0, 600.0)]
    ):
        fake_run(tmp_path / "first", "gym:Hopper-v5", "a", seed, [first], every=1000)
        fake_run(tmp_path / "second", "gym:Hopper-v5", "sac", seed + 5, [second], every=1000)
        fake_run(tmp_path / "before", "gym:Hopper-v5", "sac", seed, [before], every=1000)
    first, second, before = (load_groups(find_runs([str(tmp_path / s)])) for s in ("first", "second", "before"))
    cells = first[("gym:Hopper-v5", "a")], second[("gym:Hopper-v5", "sac")], before[("gym:Hopper-v5", "sac")]
    said = replication_table(*cells, 1000, ("P", "F", "O"))
    # 50 +- t(4) 2.776 x sqrt(100^2/3 + 100^2/3) = 50 +- 227.
    assert "| F - P (the same config) | 1150 ± 100 (3) | 1100 ± 100 (3) | +50 [-177, +277] |" in said, said
    assert "| P - O (the finding) | 1100 ± 100 (3) | 550 ± 50 (3) | +550 [" in said, said
    assert "| F - O (its replication) | 1150 ± 100 (3) | 550 ± 50 (3) | +600 [" in said, said
    assert "| both together - O | 1125 ± 94 (6) | 550 ± 50 (3) | +575 [" in said, said
    for word in ("ahead", "behind", "comparable", "undecided"):
        assert word not in said
    assert replication_table(cells[0], cells[1][:1], cells[2], 1000, ("P", "F", "O")) == ""  # One seed: no row.


def test_the_field_studys_page_describes_its_change_and_re_reads_sac_parity(tmp_path):
    """Against the committed old study and SB3 cells: fake field cells of `sac` on Hopper-v5 at 100k."""
    for seed, value in enumerate([1100.0, 900.0, 1300.0, 1000.0, 1200.0]):
        fake_run(tmp_path, "gym:Hopper-v5", "sac", seed + 5, [value], every=100_000)
    groups = load_groups(find_runs([str(tmp_path)]))
    text = "\n".join(gym._field_sections(groups, 100_000, "gym100k_field"))
    assert "| gym:Hopper-v5 | sac | " in text and "gym100k_field - gym100k" in text, text
    assert "| gym:Hopper-v5 | sac | 556 ± 231 (5) | 1100 ± 158 (5) | +544 [+249, +839] |" in text, text
    assert "| Hopper-v5 | sac - sb3-sac | 5, 5 |" in text.split("re-read")[1], text  # SB3's committed cells.
    replicated = text.split("seeds of its own")[1]  # Against the committed parity arm (0-4) and gym100k's `sac`.
    assert "| both together - `sac` (gym100k) | " in replicated and " (10) | 556 ± 231 (5) |" in replicated, text
    assert "Walker2d" not in replicated, text  # No field cell there.


@pytest.mark.parametrize(
    "name, says, never",
    [
        ("gym100k", ["Seeds 0-4 trained", "the paper's pair (`sspg-fixed - sac-fixed`)", "HalfCheetah", "crosses"], []),
        ("gym100k_field", ["Seeds 5-9 trained", "our defaults' pair (`sspg - sac`)"], ["sac-fixed", "HalfCheetah"]),
        ("gym300k", ["Seeds 0-4 in cells of 2", "300k steps", "with updates from step 257"], ["no update before"]),
    ],
)
def test_a_gym_pages_protocol_is_its_own_sweep_files_seeds_arms_and_tasks(name, says, never):
    """A page copied from another study's protocol would state seeds or arms its cells never ran."""
    budget = "300k" if name == "gym300k" else "100k"
    updates = gym.FIELD_UPDATES if name.endswith("field") else gym.OLD_UPDATES
    text = gym._protocol(name, budget, "", updates)
    for phrase in says:
        assert phrase in text, (phrase, text)
    for phrase in never:
        assert phrase not in text, (phrase, text)


def test_the_aggregate_over_tasks_says_why_it_has_no_row_before_two_tasks_have_cells():
    """One task's cells give no aggregate: the page says why rather than leave its heading over nothing."""
    said = gym._overall_section({})
    assert "none yet" in said and "two of the paper's tasks" in said, said
    assert "|" not in said, said
