"""The results tools' input: tables and pages refuse non-finite, duplicated or mis-shaped logs and references in one
line, and say what their numbers are where they could mislead."""

import json
import re

import pytest

from eval import table
from eval.plot import find_runs, load_groups
from eval.results import figures, tables
from eval.results.reference import load_reference
from tests.cli import PLOT, TABLE, cli, one_line_error
from tests.fakes import fake_run


def _runs(root, seeds: int = 5):
    for agent, base in (("sspg", 900), ("sac", 100)):
        for seed in range(seeds):
            fake_run(root, "dmc:a-run", agent, seed, [base / 2 + seed, base + seed])
    return root


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_the_tables_refuse_non_finite_returns_naming_the_file_and_row(tmp_path, bad):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    run = fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 2.0])
    path = run / "metrics" / "eval.csv"
    path.write_text(path.read_text().replace("\n2000,2.0,", f"\n2000,{bad},"))
    for tool in (TABLE, PLOT):
        done = cli(tool, str(tmp_path), "--out", str(tmp_path / "out" / "x"))
        one_line_error(done, f"{path}: the row at step 2000 has eval_return_mean {float(bad)}", warnings=True)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_cut_rows_are_warned_with_the_file_and_seeds_yet_to_evaluate_are_in_progress(tmp_path):
    for seed in (0, 1, 2):
        fake_run(tmp_path, "dmc:walker-walk", "sac", seed, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 1, [1.0, 2.0])
    cut = fake_run(tmp_path, "dmc:walker-walk", "sspg", 2, [1.0, 2.0]) / "metrics" / "eval.csv"
    cut.write_text(cut.read_text() + "3000,7.")  # A row cut mid-write.
    empty = fake_run(tmp_path, "dmc:walker-walk", "sspg", 3, [])  # A header, no rows yet.
    started = tmp_path / "sspg-started" / "seed4"  # A run that has written only its config.
    started.mkdir(parents=True)
    (started / "config.json").write_text((empty / "config.json").read_text().replace('"seed": 3', '"seed": 4'))
    done = cli(TABLE, str(tmp_path), "--baseline", "sac", "--steps", "2000", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    assert f"warning: dropped 1 cut or unreadable row(s) of {cut}" in done.stderr
    assert "| sspg | 3 of 5 |" in done.stdout
    assert "In progress at 2000 steps: sspg (2 seeds short)." in done.stdout


@pytest.mark.parametrize(
    "reference,fragment",
    [
        ({"normalise": {"dmc:walker-walk": float("nan")}}, "the normalising score of dmc:walker-walk is nan"),
        ({"normalise": {"dmc:walker-walk": float("inf")}}, "the normalising score of dmc:walker-walk is inf"),
        (
            {"published": [{"agent": "SAC", "source": "x", "step": 2000, "scores": {"dmc:walker-walk": "700"}}]},
            "'SAC' on dmc:walker-walk is '700', not a finite number",
        ),
        (
            {"published": [{"agent": "SAC", "source": "x", "step": 2000, "scores": {"dmc:walker-walk": [1, "NaN"]}}]},
            "'SAC''s spread on dmc:walker-walk is 'NaN'",
        ),
    ],
)
def test_reference_files_hold_finite_numbers_only(tmp_path, reference, fragment):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps(reference))  # json writes NaN and Infinity as Python reads them back.
    done = cli(TABLE, str(tmp_path), "--reference", str(ref), "--out", str(tmp_path / "t"))
    one_line_error(done, fragment, warnings=True)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_one_seed_per_agent_gets_no_verdict(tmp_path):
    fake_run(tmp_path, "dmc:walker-walk", "sac", 0, [1.0, 2.0])
    fake_run(tmp_path, "dmc:walker-walk", "sspg", 0, [1.0, 9.0])
    done = cli(TABLE, str(tmp_path), "--baseline", "sac", "--out", str(tmp_path / "t"))
    assert done.returncode == 0, done.stderr
    assert "no verdict: fewer than 2 seeds" in done.stdout and "ahead" not in done.stdout


def test_the_table_refuses_a_seed_given_twice_naming_both_runs(tmp_path):
    fake_run(tmp_path / "a", "dmc:cartpole-swingup", "sac", 0, [1.0, 2.0])
    fake_run(tmp_path / "a", "dmc:cartpole-swingup", "sac", 1, [1.0, 3.0])
    for folders in ([tmp_path / "a", tmp_path / "a"], [tmp_path / "a", tmp_path / "copy"]):
        if not (tmp_path / "copy").exists():
            import shutil

            shutil.copytree(tmp_path / "a", tmp_path / "copy")
        done = cli(TABLE, *map(str, folders), "--out", str(tmp_path / "t"))
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 2 and len(lines) == 1, done.stderr
        assert "dmc:cartpole-swingup sac seed 0" in lines[0] and "twice" in lines[0], lines[0]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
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


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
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


def test_the_curves_of_eval_plot_say_their_band_is_one_std(tmp_path):
    from eval import plot

    fig = plot.curves(load_groups(find_runs([str(_runs(tmp_path / "runs"))])))
    assert [ax.get_legend().get_title().get_text() for ax in fig.axes] == ["band: one std over seeds"]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_no_aggregate_says_why_in_one_readable_sentence(tmp_path):
    """Two tasks, one whose best mean is near zero: left out, fewer than 2 remain; the line reads as a sentence."""
    for agent in ("sspg", "sac"):
        for seed in range(3):
            fake_run(tmp_path / "runs", "dmc:a-run", agent, seed, [500 + seed])
            fake_run(tmp_path / "runs", "dmc:b-run", agent, seed, [0.001 * (seed - 1)])
    text = tables.tables(load_groups(find_runs([str(tmp_path / "runs")])), None)
    line = next(line for line in text.splitlines() if line.startswith("No aggregate"))
    assert line.startswith("No aggregate: fewer than 2 tasks are left. Left out of the aggregate, where dividing")


def _rewrite(path, old, new):
    path.write_text(path.read_text().replace(old, new, 1))


@pytest.mark.parametrize(
    "damage, said",
    [
        (
            lambda run: _rewrite(run / "metrics" / "eval.csv", "eval_return_mean", "eval_return"),
            "no 'eval_return_mean'",
        ),
        (lambda run: _rewrite(run / "metrics" / "eval.csv", "step,eval", "step_,eval"), "no 'step' column"),
        (lambda run: _rewrite(run / "metrics" / "train.csv", ",-40.0\n", ",nan\n"), "has episode_return nan"),
        (lambda run: _rewrite(run / "metrics" / "train.csv", "episode_return", "ret"), "no 'episode_return' column"),
    ],
)
def test_a_damaged_log_is_refused_in_one_line_naming_its_file(tmp_path, damage, said):
    """Where a page reads a number (the evaluations, the random phase's returns, the last training episodes), a
    missing column, a non-number or a non-finite return is refused naming the file: never a traceback, never a NaN."""
    from eval.plot import RunError
    from eval.results.training import episodes

    run = fake_run(tmp_path, "gym:Reacher-v5", "sac", 0, [1.0, 2.0], random=[-40.0, -44.0])
    assert len(load_groups(find_runs([str(tmp_path)]))) == 1 and episodes(str(run))[1]  # As written, it reads.
    damage(run)
    with pytest.raises(RunError, match=re.escape(said)) as caught:
        load_groups(find_runs([str(tmp_path)]))
        episodes(str(run))
    assert "\n" not in str(caught.value) and str(run) in str(caught.value), caught.value


def test_a_non_finite_training_return_after_the_random_phase_is_refused_by_the_papers_metric(tmp_path):
    from eval.plot import RunError
    from eval.results.training import episodes

    run = fake_run(tmp_path, "gym:Reacher-v5", "sac", 0, [1.0, 2.0], random=[-40.0, -44.0])
    with open(run / "metrics" / "train.csv", "a") as f:
        f.write("500,3,inf\n")  # After start_steps (100): not the random phase, but the last training episode.
    with pytest.raises(RunError, match="the row at step 500 has episode_return inf"):
        episodes(str(run))


@pytest.mark.parametrize(
    "tool, args, said",
    [
        (TABLE, ["--steps", "abc"], "argument --steps: invalid int value: 'abc' (see --help)"),
        (TABLE, ["--nosuch"], "unrecognized arguments: --nosuch"),
        (PLOT, ["--every", "x"], "unrecognized arguments: --every x (see --help)"),
    ],
)
def test_a_bad_argument_to_the_results_tools_is_one_line_not_a_usage_block(tmp_path, tool, args, said):
    _runs(tmp_path / "runs")
    done = cli(tool, str(tmp_path / "runs"), *args)
    one_line_error(done, said)


@pytest.mark.parametrize("config", [{"env": "dmc:a-run"}, {"env": "dmc:a-run", "seed": 0, "agent": "sac"}, []])
def test_a_config_json_that_is_not_a_runs_is_refused_in_one_line(tmp_path, config):
    run = fake_run(tmp_path / "runs", "dmc:a-run", "sac", 0, [1.0])
    (run / "config.json").write_text(json.dumps(config))
    done = cli(TABLE, str(tmp_path / "runs"), "--out", str(tmp_path / "t"))
    one_line_error(done, "config.json")
    assert not (tmp_path / "t.md").exists()
