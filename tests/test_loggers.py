"""Loggers by config: names checked before a run, each seed's loggers built from its context, every step
logged once across a kill and resume, and Weights & Biases offline runs read back from what they wrote."""

import contextlib
import glob
import json
import os
import struct
import subprocess
import sys
import time

import pytest

from launch.loggers import read_rows
from launch.training import resolve
from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.fakes import kill_at_checkpoint, smoke_config

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN = os.path.join(ROOT, "launch", "run.py")


@pytest.mark.parametrize(
    "loggers,fragment",
    [
        (("csv", "nope"), "loggers: 'nope' is not a logger; the loggers are csv, tensorboard, jsonl, wandb"),
        (("tensorboard",), "loggers must include 'csv'"),
        (("csv", "csv"), "loggers holds duplicates"),
        ("csv", "loggers must be a tuple of names"),
        (
            ("csv", "no_such_pkg.mod:Logger"),
            "loggers 'no_such_pkg.mod:Logger': module 'no_such_pkg.mod' cannot be imported",
        ),
        (("csv", "launch.loggers.csv:Nope"), "loggers 'launch.loggers.csv:Nope': launch.loggers.csv has no 'Nope'"),
        (("csv", "launch.loggers.csv:read_rows"), "loggers: 'launch.loggers.csv:read_rows' is not a Logger class"),
    ],
)
def test_bad_logger_names_are_refused_before_the_run(tmp_path, loggers, fragment):
    config = smoke_config(tmp_path).to_dict()
    config["loggers"] = loggers
    with pytest.raises(ConfigError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        resolve.resolve_config(config)
    assert not (tmp_path / "run").exists()


def test_a_logger_whose_package_is_missing_names_the_pip_install(tmp_path, monkeypatch):
    import launch.loggers.wandb as wandb_logger

    monkeypatch.setattr(wandb_logger.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ConfigError, match="'wandb' needs a package that is not installed here: pip install wandb"):
        train(smoke_config(tmp_path, loggers=("csv", "wandb")))


def _jsonl_steps(path):
    with open(path) as f:
        return [json.loads(line)["step"] for line in f]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_killed_and_resumed_run_logs_every_step_once_to_a_logger_that_only_appends(tmp_path):
    workdir = str(tmp_path / "run")
    flags = ["num_steps=600", "checkpoint_every=200", "eval_every=100", "progress=False", f"workdir={workdir}"]
    flags.append("loggers=('csv', 'jsonl')")
    cmd = [sys.executable, RUN, "--config=configs/smoke.py", *(f"--config.{f}" for f in flags)]
    kill_at_checkpoint(cmd, workdir, 200)
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    for stream in ("train", "eval"):
        steps = _jsonl_steps(os.path.join(workdir, "metrics", f"{stream}.jsonl"))
        csv_steps = [int(r["step"]) for r in read_rows(os.path.join(workdir, "metrics", f"{stream}.csv"))[1]]
        assert steps == csv_steps and len(set(steps)) == len(steps), stream  # Each step once, in order.


# --- Weights & Biases, offline ------------------------------------------------------------------


def _wandb_records(path):
    """The records of a `.wandb` file: W&B's header, then LevelDB-log records of 32 KiB blocks."""
    from wandb.proto import wandb_internal_pb2

    data = open(path, "rb").read()
    assert data[:4] == b":W&B"
    pos, block, chunks, pending = 7, 32768, [], b""
    while pos + 7 <= len(data):
        left = block - pos % block
        if left < 7:  # A block's tail too short for a header is padding.
            pos += left
            continue
        _, length, kind = struct.unpack("<IHB", data[pos : pos + 7])
        pos += 7
        if kind == 0:
            pos += left - 7
            continue
        chunk, pos = data[pos : pos + length], pos + length
        if kind == 1:  # A whole record; else its first, middle and last pieces.
            chunks.append(chunk)
        elif kind == 2:
            pending = chunk
        elif kind == 3:
            pending += chunk
        elif kind == 4:
            chunks.append(pending + chunk)
    return [wandb_internal_pb2.Record.FromString(c) for c in chunks]


def _finished_records(path, timeout=60.0):
    """A `.wandb` file's records once its run's `exit` record is in: W&B's service writes the file on
    after `finish()` returns (on a loaded machine a read at once found only its header)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        with contextlib.suppress(Exception):  # A record cut mid-write does not parse yet.
            records = _wandb_records(path)
            if records and records[-1].WhichOneof("record_type") == "exit":
                return records
        time.sleep(0.2)
    return _wandb_records(path)  # As it stands: the test's asserts say what is missing.


def _history(records):
    rows = []
    for r in records:
        if r.WhichOneof("record_type") == "history":
            rows.append({"/".join(i.nested_key) or i.key: json.loads(i.value_json) for i in r.history.item})
    return rows


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_wandb_offline_runs_hold_the_csv_rows_the_config_and_the_videos_and_a_resume_continues_them(
    tmp_path, monkeypatch
):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    settings = {"loggers": ("csv", "wandb"), "eval_every": 100, "checkpoint_every": 100, "video_every": 200}
    train(smoke_config(tmp_path, num_steps=200, **settings))
    train(smoke_config(tmp_path, num_steps=400, **settings))  # Resumed: the same W&B run goes on.
    workdir = tmp_path / "run"
    files = sorted(glob.glob(str(workdir / "wandb" / "offline-run-*" / "run-*.wandb")))
    assert len(files) == 2  # One per process, both of the one W&B run.
    records = [_finished_records(f) for f in files]
    run_id = (workdir / "metrics" / "wandb_run_id").read_text().strip()
    for recs in records:
        (run,) = [r.run for r in recs if r.WhichOneof("record_type") == "run"]
        assert run.run_id == run_id and run.run_group == str(workdir) and run.display_name == f"{workdir}/seed0"
        config = {u.key: json.loads(u.value_json) for u in run.config.update}
        assert config["env"] == "dmc:cartpole-swingup" and config["agent"]["name"] == "sspg"
    history = [row for recs in records for row in _history(recs)]
    for stream, column in (("train", "episode_return"), ("eval", "eval_return_mean")):
        csv_rows = read_rows(str(workdir / "metrics" / f"{stream}.csv"))[1]
        logged = [(row["_step"], row[f"{stream}/{column}"]) for row in history if f"{stream}/{column}" in row]
        assert [s for s, _ in logged] == [int(r["step"]) for r in csv_rows]  # Every row, once, in order.
        for (_, value), r in zip(logged, csv_rows):
            assert value == pytest.approx(float(r[column]), rel=1e-5)
    videos = [row["_step"] for row in history if row.get("eval/video/_type") == "video-file"]
    assert videos == [200, 400]


class _Refusing(__import__("launch.loggers.base", fromlist=["Logger"]).Logger):
    """A logger whose service refuses it at start (as MLflow's file store in maintenance mode does)."""

    def __init__(self, context):
        raise RuntimeError("file store in maintenance mode\nmore detail")

    def write(self, stream, row):
        pass


def test_a_logger_that_raises_as_it_starts_is_one_line_naming_it(tmp_path):
    from launch.loggers.run_loggers import LoggerError
    from launch.training.train import train

    config = smoke_config(tmp_path, num_steps=100)
    config.loggers = ("csv", "tests.test_loggers:_Refusing")
    with pytest.raises(LoggerError) as caught:
        train(config)
    assert str(caught.value) == (
        "logger 'tests.test_loggers:_Refusing' could not start: RuntimeError: file store in maintenance mode "
        "(drop it from --config.loggers to train without it)"
    )


def test_without_a_terminal_a_progress_line_comes_every_interval_with_the_rate_and_time_left(capsys):
    from launch.loggers.terminal import Progress

    now = [0.0]
    progress = Progress(total=10_000, initial=0, enabled=True, every=60.0, clock=lambda: now[0])
    for step in range(10, 1001, 10):
        now[0] = step / 10.0  # 10 steps a second.
        progress.step(step)
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["step 600 of 10000: 10.0 steps/s, about 15 min left"]  # At 60 s; the next is due at 120 s.
    quiet = Progress(total=10_000, initial=0, enabled=False, every=60.0, clock=lambda: now[0])
    now[0] = 1e6
    quiet.step(5000)
    assert capsys.readouterr().out == ""  # progress=False (a sweep's cell): no lines.
