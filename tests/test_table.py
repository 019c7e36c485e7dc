"""eval/table.py on fake runs: the numbers, the published rows, the baseline's differences, and bad input."""

import json

import numpy as np
import pytest

from eval import table
from eval.plot import find_runs, load_groups
from eval.results import figures, stats, tables
from eval.results.reference import load_reference
from eval.results.verdicts import verdict
from tests.fakes import fake_run

SSPG = {"dmc:a-run": [900, 910, 920, 930, 940], "dmc:b-run": [400, 500, 600, 700, 800]}
SAC = {"dmc:a-run": [100, 110, 120, 130, 140], "dmc:b-run": [450, 550, 650, 750, 850]}


def _sweep(root, short_seed: bool = False):
    """Two tasks x {sspg, sac} x 5 seeds, evaluated at 1000 and 2000 steps; the returns above are at 2000."""
    for agent, finals in (("sspg", SSPG), ("sac", SAC)):
        for env, values in finals.items():
            for seed, value in enumerate(values):
                cut = short_seed and agent == "sac" and env == "dmc:b-run" and seed == 4
                fake_run(root, env, agent, seed, [value / 2] if cut else [value / 2, value])
    return root


def _reference(path, **extra):
    reference = {
        "normalise": {"dmc:a-run": 1000, "dmc:b-run": 1000},
        "published": [
            {"agent": "State SAC", "source": "a paper", "step": 2000, "scores": {"dmc:a-run": [500, 5]}, **extra},
            {"agent": "SAC", "source": "a CSV", "step": 2000, "scores": {"dmc:a-run": 300, "dmc:b-run": 700}},
        ],
    }
    path.write_text(json.dumps(reference))
    return str(path)


def _row(text: str, section: str, agent: str) -> str:
    block = text[text.index(section) :]
    return next(line for line in block.splitlines() if line.startswith(f"| {agent} |"))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_table_rows_hold_the_csvs_numbers_and_the_published_figures(tmp_path, capsys):
    runs = _sweep(tmp_path / "runs")
    out = str(tmp_path / "out" / "results")
    ref = _reference(tmp_path / "ref.json")
    assert table.main([str(runs), "--reference", ref, "--baseline", "sac", "--out", out]) == 0
    text = open(out + ".md").read()
    assert open(out + ".png", "rb").read()[:4] == b"\x89PNG"
    # Mean, and IQM (5 seeds: 25% trimmed from each end is 1.25 seeds, the fractional weight of rliable's scipy).
    row = _row(text, "### dmc:a-run at 2000 steps", "sspg")
    assert row.startswith("| sspg | 5 | 920.0 [")
    assert "+800.0 [" in row and row.endswith(": ahead (margin 12.0) |")  # 10% of sac's 120.
    # -50 [-281, +181] against a margin of 65 (10% of sac's 650, no random phase logged): the interval allows both.
    assert _row(text, "### dmc:b-run at 2000 steps", "sspg").endswith(": undecided (margin 65.0) |")
    assert "| State SAC, published (a paper) | - | 500.0 ± 5 (std) | - | - |" in text
    # The aggregate divides by the reference's 1000: sspg (0.92 + 0.60) / 2, and the CSV's SAC (0.3 + 0.7) / 2.
    aggregate = text[text.index("### Aggregate over 2 tasks") : text.index("| task | comparison")]
    assert aggregate.startswith("### Aggregate over 2 tasks (returns divided by 1000, the reference's normalising")
    assert "| sspg | 2 x 5 | 0.760 [" in aggregate
    assert "| SAC, published (a CSV) | 2 x - | 0.500 | - |" in aggregate
    assert "State SAC" not in aggregate  # It covers one task of two.
    # One verdict a row, each checked at the evaluation before (at 1000 steps the same verdict: steady).
    # Welch's t: se 10 on 8 degrees of freedom, 800 +- 2.306 x 10.
    assert "| a-run | sspg - sac | 5, 5 | +800 [+777, +823] | 12 | **ahead** | steady | - |" in text
    undecided = next(line for line in text.splitlines() if line.startswith("| b-run | sspg - sac |"))
    # The true -50 sits 15 inside the margin of 65 at sd 158: an interval off -65 needs hundreds of seeds.
    assert "| 65 | **undecided** | steady | hundreds or more (post hoc over 200; " in undecided
    # Where our baseline stands against each published figure: sac's a-run seeds are 100-140, b-run 450-850.
    assert "| a-run | 2k | 120 (5 seeds) | 500 | State SAC, published: a paper (a mean) | ours below it |" in text
    assert "| b-run | 2k | 650 (5 seeds) | 700 | SAC, published: a CSV (a mean) | within our mean's interval |" in text


def test_reading_has_a_row_for_every_agent_and_an_agent_on_some_tasks_only(tmp_path):
    runs = _sweep(tmp_path / "runs")
    for seed, value in enumerate([10, 12, 14, 16, 18]):  # A preset of sspg on one task: far behind sac there.
        fake_run(runs, "dmc:b-run", "sspg", seed, [value, value], variant="official")
    text = table.reading(load_groups(find_runs([str(runs)])), 2000, "sac")
    rows = [line.split(" | ")[:2] for line in text.splitlines()[2:]]
    assert rows == [["| a-run", "sspg - sac"], ["| b-run", "sspg - sac"], ["| b-run", "sspg:official - sac"]]
    assert "| -636 [" in text and "**behind** | steady" in text


def test_a_verdict_the_evaluations_before_the_budget_do_not_share_is_named_with_theirs(tmp_path):
    """One seed's jump at the last evaluation makes sspg "ahead" there alone: its row says so, with the
    verdicts and differences of the two evaluations before it; a lead held at all three is steady."""
    runs = tmp_path / "runs"
    for seed in range(5):
        fake_run(runs, "dmc:a-run", "sac", seed, [100 + seed, 100 + seed, 100 + seed, 100 + seed])
        fake_run(runs, "dmc:a-run", "sspg", seed, [100 + seed, 100 - seed, 100 + seed, 900 + seed])
        fake_run(runs, "dmc:b-run", "sac", seed, [10 + seed] * 4)
        fake_run(runs, "dmc:b-run", "sspg", seed, [500 + seed] * 4)
    text = table.reading(load_groups(find_runs([str(runs)])), 4000, "sac")
    a_run = next(line for line in text.splitlines() if line.startswith("| a-run"))
    # 2k: -4 [-6, -2], worse but inside the margin of 10: comparable, as the rule reads it.
    assert "**ahead** | 2k comparable, -4 [" in a_run and "; 3k comparable, +0.0 [" in a_run, (
        a_run
    )  # Decimals by margin.
    assert next(line for line in text.splitlines() if line.startswith("| b-run")).endswith("**ahead** | steady | - |")


def test_the_figure_keeps_each_agents_colour_in_every_panel_and_has_one_legend(tmp_path):
    runs = _sweep(tmp_path / "runs")
    for seed in range(3):  # An agent on the second task only: the one that would shift colours per panel.
        fake_run(runs, "dmc:b-run", "aaa", seed, [1, 2])
    fig = figures.draw(load_groups(find_runs([str(runs)])), load_reference(_reference(tmp_path / "ref.json")))
    colours = {}
    for ax in fig.axes:
        assert ax.get_legend() is None
        for line in ax.get_lines():
            if not line.get_label().startswith("_"):
                colours.setdefault(line.get_label(), set()).add(line.get_color())
    assert set(colours) == {"aaa", "sac", "sspg"} and all(len(c) == 1 for c in colours.values())
    assert len({c.pop() for c in colours.values()}) == 3
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == [
        "aaa (n=3)",
        "sac (n=5)",
        "sspg (n=5)",
        "State SAC, published (a paper)",
        "SAC, published (a CSV)",
    ]


def test_the_figure_leaves_out_published_figures_past_its_budget_and_names_the_budget_of_twins(tmp_path):
    runs = _sweep(tmp_path / "runs")
    for env in ("dmc:c-run", "dmc:d-run"):
        fake_run(runs, env, "sac", 0, [1, 2])
    path = tmp_path / "ref.json"
    twins = [{"agent": "SAC", "source": "a CSV", "step": step, "scores": {"dmc:a-run": 300}} for step in (2000, 6000)]
    path.write_text(json.dumps({"published": twins}))
    groups, reference = load_groups(find_runs([str(runs)])), load_reference(str(path))
    both = figures.draw(groups, reference)
    labels = [t.get_text() for t in both.legends[0].get_texts()]
    assert labels[-2:] == ["SAC at 2k, published (a CSV)", "SAC at 6k, published (a CSV)"]
    assert [ax.get_xlim()[1] > 6000 for ax in both.axes if ax.get_title() == "dmc:a-run"] == [True]
    within = figures.draw(groups, reference, budget=2000)
    assert [t.get_text() for t in within.legends[0].get_texts()][-1] == "SAC, published (a CSV)"
    assert [ax.get_xlim()[1] < 6000 for ax in within.axes if ax.get_title() == "dmc:a-run"] == [True]
    assert len(within.axes) == 4 and {ax.get_subplotspec().get_geometry()[:2] for ax in within.axes} == {(2, 2)}


def test_the_figure_wraps_long_sources_so_its_legend_is_no_wider_than_its_panels(tmp_path):
    runs = _sweep(tmp_path / "runs")
    path = tmp_path / "ref.json"
    long = " ".join(["a CSV of a paper's baseline, its protocol and its version said at length"] * 3)
    sets = [{"agent": f"SAC {i}", "source": long, "step": 4000, "scores": {"dmc:a-run": 300}} for i in range(3)]
    path.write_text(json.dumps({"published": sets}))
    fig = figures.draw(load_groups(find_runs([str(runs)])), load_reference(str(path)))
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert all(len(line) <= figures.LEGEND_WIDTH for label in labels for line in label.splitlines())
    assert labels[-1].replace("\n", " ") == f"SAC 2, published ({long})"
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend, panels = fig.legends[0].get_window_extent(), [ax.get_tightbbox(renderer) for ax in fig.axes]
    assert legend.width <= fig.bbox.width
    assert legend.y1 < min(p.y0 for p in panels)  # Below every panel with its axis labels.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_table_names_seeds_short_of_the_budget(tmp_path):
    runs = _sweep(tmp_path / "runs", short_seed=True)
    out = str(tmp_path / "results")
    assert table.main([str(runs), "--steps", "2000", "--out", out]) == 0
    text = open(out + ".md").read()
    assert _row(text, "### dmc:b-run at 2000 steps", "sac").startswith("| sac | 4 of 5 | 600.0 [")
    assert "In progress at 2000 steps: sac (1 seeds short)." in text
    assert "| sac | 2 x 4 |" in text  # The aggregate takes the seeds every task has.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_table_reads_several_sweep_folders(tmp_path):
    _sweep(tmp_path / "grid")
    for seed in range(3):
        fake_run(tmp_path / "official", "dmc:a-run", "sspg", seed, [1, 2], variant="official")
    out = str(tmp_path / "results")
    assert table.main([str(tmp_path / "grid"), str(tmp_path / "official"), "--out", out]) == 0
    text = open(out + ".md").read()
    assert _row(text, "### dmc:a-run at 2000 steps", "sspg:official").startswith("| sspg:official | 3 | 2 [2, 2] |")
    assert "Not in the aggregate (not run on every task): sspg:official." in text


def test_mean_difference_interval_and_verdict():
    a, b = np.array([10.0, 11, 12, 13, 14]), np.array([0.0, 1, 2, 3, 4])
    d, low, high = stats.mean_difference(a, b)
    assert d == 10 and (low, high) == pytest.approx((10 - 2.306, 10 + 2.306), abs=1e-3)  # Welch: se 1, 8 df.
    assert verdict(low, high, 1.0) == "ahead" and verdict(-high, -low, 1.0) == "behind"
    d, low, high = stats.mean_difference(a, a[::-1])
    assert d == 0 and verdict(low, high, 100.0) == "comparable" and verdict(low, high, 1e-3) == "undecided"


def test_an_agents_intervals_do_not_move_when_another_agent_joins_the_table():
    """A cell landing adds its row; every other row's bootstrap interval stays as it was."""
    sspg, sac = np.array(SSPG["dmc:b-run"], float)[:, None], np.array(SAC["dmc:b-run"], float)[:, None]
    _, alone = stats.estimates({"sspg": sspg})
    _, joined = stats.estimates({"sac": sac, "sspg": sspg})
    np.testing.assert_array_equal(alone["sspg"], joined["sspg"])


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("{not json", "is not a reference file"),
        ('{"published": [{"agent": "x"}]}', "is not a reference file (KeyError"),
        ('{"normalise": {"dmc:a-run": 0}}', "every normalising score must be positive"),
        ('{"normalise": {"dmc:a-run": 1000}}', "no normalising score for dmc:b-run"),
        (
            '{"published": [{"agent": "x", "source": "s", "step": 1, "scores": {}, "kind": "guessed"}]}',
            "'x' has kind 'guessed'; it must be one of ('published', 'measured')",
        ),
        (
            '{"published": [{"agent": "x", "source": "s", "step": 1, "scores": {}, "seeds": 0}]}',
            "'x' has seeds 0; it must be a whole number >= 1",
        ),
        (
            '{"published": [{"agent": "x", "source": "s", "step": 1, "scores": {}, "seeds": "10"}]}',
            "'x' has seeds '10'; it must be a whole number >= 1",
        ),
    ],
)
def test_table_bad_reference_is_one_line(tmp_path, capsys, content, fragment):
    runs = _sweep(tmp_path / "runs")
    (tmp_path / "ref.json").write_text(content)
    code = table.main([str(runs), "--reference", str(tmp_path / "ref.json"), "--out", str(tmp_path / "r")])
    if code == 0:  # A reference that reads but cannot normalise every task says so in the aggregate.
        assert fragment in open(tmp_path / "r.md").read()
    else:
        err = capsys.readouterr().err
        assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1


def test_table_refuses_an_unknown_baseline_and_a_missing_reference(tmp_path, capsys):
    runs = _sweep(tmp_path / "runs")
    assert table.main([str(runs), "--baseline", "td3"]) == 2
    assert "--baseline td3 is not among the agents found (sac, sspg)" in capsys.readouterr().err
    assert table.main([str(runs), "--reference", str(tmp_path / "none.json")]) == 2
    assert "No such file" in capsys.readouterr().err


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "tiny,fragment",
    [
        ([0.004, 0.0041, 0.0039, 0.004, 0.0042], "dmc:c-run (best mean 0.00404, under 1% of the largest task's 920)"),
        ([-3.0, 1.0, 2.0, -1.0, 0.5], "dmc:c-run (best mean -0.072, within 2 standard errors (1.26) of 0)"),
    ],
)
def test_an_aggregate_leaves_out_a_task_whose_normaliser_is_near_zero(tmp_path, tiny, fragment):
    """Divided by its best mean, a task where every arm scores about 0.004 would make one arm 1.000."""
    runs = _sweep(tmp_path / "runs")
    for agent, scale in (("sspg", 1.0), ("sac", 0.72)):
        for seed, value in enumerate(tiny):
            fake_run(runs, "dmc:c-run", agent, seed, [value / 2, value * scale])
    out = str(tmp_path / "results")
    assert table.main([str(runs), "--out", out]) == 0
    text = open(out + ".md").read()
    assert "### Aggregate over 2 tasks (returns divided by the best agent's mean on each task" in text
    assert "Left out of the aggregate, where dividing by the best mean would magnify noise: " + fragment in text
    assert "Normalised by: dmc:a-run 920 (sspg's mean), dmc:b-run 650 (sac's mean)." in text
    # The two tasks left, each divided by its best mean: sspg's seeds x/920 on a-run, x/650 on b-run.
    scores = np.concatenate([np.array(SSPG["dmc:a-run"]) / 920, np.array(SSPG["dmc:b-run"]) / 650])
    assert f"| sspg | 2 x 5 | {scores.mean():.3f} [" in text


def _set_precision(run, precision: str):
    config = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps({**config, "precision": precision}))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_table_of_mixed_precision_cells_names_each_rows_precision_and_the_crossed_comparisons(tmp_path):
    runs = _sweep(tmp_path / "runs")
    for seed in range(5):  # sac's a-run cell ran in bfloat16; every other cell (no field: float32) did not.
        _set_precision(runs / f"sac-dmc_a-run-seed{seed}", "bfloat16")
    groups = load_groups(find_runs([str(runs)]))
    text = tables.tables(groups, [2000], baseline="sac")
    a_run = text[text.index("### dmc:a-run") : text.index("### dmc:b-run")]
    assert "| agent | seeds | precision | mean [95% CI] |" in a_run
    assert _row(text, "### dmc:a-run", "sac").startswith("| sac | 5 | bfloat16 | ")
    assert _row(text, "### dmc:a-run", "sspg").startswith("| sspg | 5 | float32 | ")
    assert _row(text, "### dmc:b-run", "sac").startswith("| sac | 5 | float32 | ")
    # The reading marks the one comparison that crosses precisions, and only that one.
    rows = table.reading(groups, 2000, "sac").splitlines()[2:]
    assert rows[0].startswith("| a-run | sspg - sac (float32 against bfloat16) |")
    assert rows[1].startswith("| b-run | sspg - sac | ")


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_table_of_one_precision_has_no_precision_column(tmp_path):
    runs = _sweep(tmp_path / "runs")
    for run in runs.iterdir():
        _set_precision(run, "bfloat16")  # One precision, whichever: nothing to tell rows apart by.
    groups = load_groups(find_runs([str(runs)]))
    assert "precision" not in tables.tables(groups, [2000], baseline="sac")
    assert "against" not in table.reading(groups, 2000, "sac")


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_measured_figure_set_is_labelled_measured_not_published(tmp_path):
    """A run someone made with the protocol (one seed of another library) is not a paper's figure."""
    runs = _sweep(tmp_path / "runs")
    ref = _reference(tmp_path / "ref.json", kind="measured")  # The first set, State SAC, becomes measured.
    out = str(tmp_path / "r")
    assert table.main([str(runs), "--reference", ref, "--baseline", "sac", "--out", out]) == 0
    text = open(out + ".md").read()
    assert "| State SAC, measured (a paper) | - | 500.0 ± 5 (std) | - | - |" in text
    assert "| SAC, published (a CSV) | - |" in text


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_aggregate_holds_published_sets_of_its_own_budget_only(tmp_path):
    """A reference with one agent's figures at two budgets: a table at 2000 steps aggregates the 2000 ones."""
    runs = _sweep(tmp_path / "runs")
    ref = json.loads(open(_reference(tmp_path / "ref.json")).read())
    ref["published"].append(
        {"agent": "SAC", "source": "a CSV", "step": 1000, "scores": {"dmc:a-run": 1000, "dmc:b-run": 1000}}
    )
    (tmp_path / "ref.json").write_text(json.dumps(ref))
    out = str(tmp_path / "r")
    assert table.main([str(runs), "--reference", str(tmp_path / "ref.json"), "--baseline", "sac", "--out", out]) == 0
    text = open(out + ".md").read()
    aggregate = text[text.index("### Aggregate over 2 tasks") : text.index("| task | comparison")]
    assert [line for line in aggregate.splitlines() if "published" in line] == [
        "| SAC, published (a CSV) | 2 x - | 0.500 | - |"  # (300 + 700) / 2 / 1000; not the 1000-step set's 1.000.
    ]


def test_a_single_run_is_placed_among_the_baselines_seeds_not_held_against_its_mean(tmp_path):
    """One run of another SAC is one draw: our mean's interval excluding it says nothing. It is placed among
    our seeds, where one run of the same distribution lies above (or below) all n with chance 1 in n + 1."""
    runs = _sweep(tmp_path / "runs")  # sac: a-run 100-140, b-run 450-850.
    ref = json.loads(open(_reference(tmp_path / "ref.json")).read())
    ref["published"] = [
        {
            "agent": "SB3",
            "source": "one run",
            "step": 2000,
            "seeds": 1,
            "kind": "measured",
            "scores": {"dmc:a-run": 125, "dmc:b-run": 900},
        },
        {"agent": "Low", "source": "one run too", "step": 2000, "seeds": 1, "scores": {"dmc:a-run": 50}},
    ]
    (tmp_path / "ref.json").write_text(json.dumps(ref))
    reading = table.reading(
        load_groups(find_runs([str(runs)])), 2000, "sac", load_reference(str(tmp_path / "ref.json"))
    )
    assert "ours below it" not in reading and "ours above it" not in reading  # Neither set is a mean.
    places = [line.rsplit(" | ", 1)[-1] for line in reading.splitlines() if "one run" in line]
    assert places == [
        "among our seeds (2 of 5 above it) |",
        "above all 5 of our seeds (chance 1 in 6 for one run of the same distribution) |",
        "below all 5 of our seeds (chance 1 in 6 for one run of the same distribution) |",
    ], reading


def test_a_mean_of_several_runs_is_still_held_against_our_mean(tmp_path):
    """`seeds` above 1 (or unsaid) keeps the interval verdict; only a single run is placed among seeds."""
    runs = _sweep(tmp_path / "runs")
    ref = _reference(tmp_path / "ref.json", seeds=10)  # State SAC: a-run 500, a mean of 10 runs.
    reading = table.reading(load_groups(find_runs([str(runs)])), 2000, "sac", load_reference(ref))
    assert "| a-run | 2k | 120 (5 seeds) | 500 | State SAC, published: a paper (mean of 10 runs) | ours below it |" in (
        reading
    )
    assert "of our seeds" not in reading


@pytest.mark.parametrize(
    "rows, said",
    [
        ([(1000, 5.0), (2000, -1e308)], "not a finite return"),  # Overflowed a mean: +5e307 [+0, +nan] once.
        ([(1000, 5.0), (1000, 7.0)], "step 1000 has 2 rows"),  # Two rows of one step conflict.
        ([(1000, 5.0), (1000, 5.0)], "step 1000 has 2 rows"),  # Duplicated: it would count twice somewhere.
    ],
)
def test_an_absurd_or_repeated_evaluation_row_is_refused_naming_the_file(tmp_path, rows, said):
    import csv

    from eval.plot import RunError

    run = fake_run(tmp_path, "dmc:a-run", "sac", 0, [1.0])
    with open(run / "metrics" / "eval.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["step", "eval_return_mean", "eval_return_std", "eval_episodes", "wall_time"])
        writer.writerows([step, value, 0, 5, 0] for step, value in rows)
    with pytest.raises(RunError, match=said) as caught:
        load_groups(find_runs([str(tmp_path)]))
    assert "eval.csv" in str(caught.value) and "\n" not in str(caught.value)


def test_an_unwritable_out_is_refused_before_the_work(tmp_path, capsys):
    import os

    runs = _sweep(tmp_path / "runs")
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("root ignores the folder's mode here")
        assert table.main([str(runs), "--out", str(locked / "results")]) == 2
    finally:
        os.chmod(locked, 0o700)
    said = capsys.readouterr().err.strip()
    assert said.startswith("error: --out") and "not writable" in said and "\n" not in said


def test_an_out_whose_folder_cannot_be_made_is_one_line(tmp_path, capsys):
    runs = _sweep(tmp_path / "runs")
    (tmp_path / "afile").write_text("")
    assert table.main([str(runs), "--out", str(tmp_path / "afile" / "sub" / "results")]) == 2
    said = capsys.readouterr().err.strip()
    assert said.startswith("error: --out") and "cannot be made" in said and "\n" not in said
