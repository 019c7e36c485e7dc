"""A run's history across resumes: damaged or missing metric rows said, reruns that write nothing, the clock carried."""

import os
import shutil

import pytest

from launch.training import checkpoints
from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.fakes import checkpointed_run, save_edited_checkpoint, smoke_config


@pytest.fixture(scope="module")
def run_of_400(tmp_path_factory):
    """A finished 400-step smoke run (its checkpoint at the end), which a test copies before damaging it."""
    root = tmp_path_factory.mktemp("run_of_400")
    train(smoke_config(root, num_steps=400))
    return root / "run"


@pytest.fixture(scope="module")
def checkpointed_400(tmp_path_factory):
    """`checkpointed_run`'s 400 steps (a checkpoint and an evaluation every 200), which a test copies."""
    return checkpointed_run(tmp_path_factory.mktemp("checkpointed_400"))


def _copy(run, tmp_path):
    """`run` copied to `tmp_path/run`, where `smoke_config(tmp_path)` resumes it (`latest` is a relative link)."""
    return shutil.copytree(run, tmp_path / "run", symlinks=True)


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "damage,lost",
    [
        (lambda text: text + "garbage,line\n", []),
        (lambda text: text + "\0\0\0\0\n", []),
        (lambda text: text[: text.rindex("\n", 0, len(text) - 1) + 5], [400]),  # The last row cut mid-line.
        (lambda text: text.replace("\n", "\n\0\0,x\n", 1), []),
    ],
    ids=["garbage", "nul", "cut", "garbage-in-the-middle"],
)
def test_resume_drops_damaged_metric_rows_with_a_warning_and_keeps_the_rest(tmp_path, damage, lost, capsys, run_of_400):
    _copy(run_of_400, tmp_path)
    path = tmp_path / "run" / "metrics" / "train.csv"
    good = path.read_text()
    path.write_text(damage(good))
    summary = train(smoke_config(tmp_path, num_steps=600))
    assert summary["steps"] == 600
    assert "warning: dropped" in capsys.readouterr().out
    lines = path.read_text().splitlines()
    steps = [int(line.split(",")[0]) for line in lines[1:]]
    assert steps == [s for s in range(50, 601, 50) if s not in lost]


def test_wall_time_carries_over_a_resume(tmp_path):
    # The checkpoint is made to say a day had passed: a clock started afresh at the resume could not reach it.
    train(smoke_config(tmp_path, num_steps=200))
    path = os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")
    state = checkpoints.load(path)
    save_edited_checkpoint({**state, "wall_time": 86400.0}, path)
    summary = train(smoke_config(tmp_path, num_steps=400))
    last = float((tmp_path / "run" / "metrics" / "eval.csv").read_text().splitlines()[-1].split(",")[-1])
    # The CSV keeps 6 significant digits (86400.66 is written 86400.7): the summary is compared as written.
    assert 86400.0 < last <= float(f"{summary['wall_time']:.6g}") and summary["wall_time"] < 86400.0 + 600


def test_a_rerun_of_a_finished_run_reports_its_evaluations_from_its_files(tmp_path):
    first = train(smoke_config(tmp_path, num_steps=200, eval_every=100, checkpoint_every=100))
    again = train(smoke_config(tmp_path, num_steps=200, eval_every=100, checkpoint_every=100))
    assert again["steps"] == 200 and len(again["last_eval"]) == 1
    assert again["last_eval"][0]["eval_return_mean"] == pytest.approx(first["last_eval"][0]["eval_return_mean"])
    assert again["last_eval"][0]["step"] == 200


def test_a_rerun_of_a_finished_run_adds_no_row_and_a_smaller_num_steps_is_refused(tmp_path):
    settings = {"num_steps": 300, "eval_every": 200, "checkpoint_every": 200}  # The last evaluation off the grid.
    train(smoke_config(tmp_path, **settings))
    eval_csv = tmp_path / "run" / "metrics" / "eval.csv"
    before = eval_csv.read_text()
    for _ in range(2):
        train(smoke_config(tmp_path, **settings))
    assert eval_csv.read_text() == before
    config = (tmp_path / "run" / "config.json").read_text()
    with pytest.raises(ConfigError, match="has trained 300 steps, more than num_steps=200"):
        train(smoke_config(tmp_path, **{**settings, "num_steps": 200}))
    assert (tmp_path / "run" / "config.json").read_text() == config


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "damage, said",
    [
        (
            lambda m: __import__("shutil").rmtree(m),
            ["eval.csv has no rows for steps 200 to 400", "train.csv has no rows"],
        ),
        (lambda m: (m / "train.csv").write_text(""), ["train.csv has no rows, though the checkpoint is at step 400"]),
    ],
)
def test_history_lost_between_runs_is_said_on_resume(tmp_path, capsys, damage, said, checkpointed_400):
    run = _copy(checkpointed_400, tmp_path)
    damage(run / "metrics")
    capsys.readouterr()
    train(smoke_config(tmp_path, num_steps=600, checkpoint_every=200, eval_every=200))
    out = capsys.readouterr().out
    for line in said:
        assert line in out, out


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_metrics_file_with_a_foreign_header_is_refused_not_merged(tmp_path, checkpointed_400):
    from launch.loggers.csv import ForeignMetricsFile

    run = _copy(checkpointed_400, tmp_path)
    (run / "metrics" / "eval.csv").write_text("garbage;header\n1;2\n")
    with pytest.raises(ForeignMetricsFile, match="does not begin with a metrics header .* move it aside"):
        train(smoke_config(tmp_path, num_steps=600, checkpoint_every=200, eval_every=200))
    assert (run / "metrics" / "eval.csv").read_text() == "garbage;header\n1;2\n"  # Nothing merged into it.
