"""Reliability, round 4: bad input to the results tools gets one line and leaves the last page in place; a table says
what its numbers are where they could mislead."""

import json

import pytest

from eval import table
from eval.plot import find_runs, load_groups
from eval.results import figures, tables
from eval.results.reference import load_reference
from tests.fakes import fake_run


def _runs(root, seeds: int = 5):
    for agent, base in (("sspg", 900), ("sac", 100)):
        for seed in range(seeds):
            fake_run(root, "dmc:a-run", agent, seed, [base / 2 + seed, base + seed])
    return root


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--steps", "-5"], "--steps -5: a step budget is a positive number of steps"),
        (["--steps", "0"], "--steps 0: a step budget is a positive number of steps"),
        (["--steps", "1500"], "--steps 1500: no run evaluated at that step (they evaluate at 1000, 2000)"),
    ],
)
def test_a_bad_step_budget_is_one_line_and_leaves_the_last_table(tmp_path, capsys, flags, message):
    runs = _runs(tmp_path / "runs")
    out = tmp_path / "r"
    assert table.main([str(runs), "--out", str(out)]) == 0
    before = (tmp_path / "r.md").read_text()
    capsys.readouterr()
    assert table.main([str(runs), *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {message}") and "\n" not in err
    assert (tmp_path / "r.md").read_text() == before  # Not overwritten with an empty table.


@pytest.mark.parametrize("content", ['{"scores": {"dmc:a-run": 1}}', "[1, 2, 3]", '{"about": "only words"}'])
def test_a_json_that_is_not_a_reference_set_is_refused_not_ignored(tmp_path, capsys, content):
    runs = _runs(tmp_path / "runs")
    (tmp_path / "ref.json").write_text(content)
    assert table.main([str(runs), "--reference", str(tmp_path / "ref.json"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "is not a reference file" in err and "expected" in err


def test_a_two_seed_interval_says_it_spans_its_two_values(tmp_path):
    groups = load_groups(find_runs([str(_runs(tmp_path / "runs", seeds=2))]))
    text = tables.tables(groups, [2000])
    assert "| sspg | 2 (the interval spans its 2 seeds' values) |" in text


def test_a_reference_at_another_budget_is_named_not_dropped(tmp_path):
    runs = _runs(tmp_path / "runs")
    ref = {"published": [{"agent": "SAC", "source": "a CSV", "step": 300000, "scores": {"dmc:a-run": 700}}]}
    (tmp_path / "ref.json").write_text(json.dumps(ref))
    text = tables.tables(load_groups(find_runs([str(runs)])), [2000], load_reference(str(tmp_path / "ref.json")))
    assert "Reference figures at budgets these tables do not show (pass `--steps` to see them): SAC at 300000." in text


def test_the_figure_says_what_its_band_is(tmp_path):
    fig = figures.draw(load_groups(find_runs([str(_runs(tmp_path / "runs"))])))
    assert fig.legends[0].get_title().get_text() == "line: mean over seeds; band: its 95% bootstrap interval"


def test_a_small_difference_keeps_a_decimal(tmp_path):
    from eval.results.verdicts import Verdict

    assert Verdict(0.6, -26.5, 28.3, 83.1).shown() == "+0.6 [-26.5, +28.3]"
    assert Verdict(-33.3, -116.8, 64.6, 30.2).shown() == "-33 [-117, +65]"
