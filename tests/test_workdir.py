"""One writer per workdir (its lock), and a workdir, its metrics or its lock removed under a running run."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from launch.training import checkpoints
from tests.cli import ROOT, RUN, SMOKE, cli, one_line_error, started_until, wait_or_kill
from tests.fakes import smoke_run_with_a_checkpoint


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_second_run_on_a_busy_workdir_is_refused_and_the_csvs_stay_intact(tmp_path):
    workdir = tmp_path / "run"
    args = [RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=2000"]
    first = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (workdir / "metrics" / "train.csv").exists():
        time.sleep(0.05)
    second = cli(*args)
    one_line_error(second, f"in use by another run (pid {first.pid})")
    out, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    with open(workdir / "metrics" / "train.csv") as f:
        lines = f.read().splitlines()
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines)
    steps = [int(line.split(",")[0]) for line in lines[1:]]
    assert steps == list(range(50, 2001, 50))  # Every 50-step episode once, in order.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_killed_run_never_blocks_its_own_resume(tmp_path):
    workdir = tmp_path / "run"
    args = [RUN, f"--config={SMOKE}", f"--config.workdir={workdir}", "--config.num_steps=100000"]
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not checkpoints.list_checkpoints(str(workdir / "checkpoints")):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = cli(*args[:-1], "--config.num_steps=400")
    assert done.returncode == 0, done.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_workdir_deleted_under_a_run_stops_it_with_one_line(tmp_path):
    workdir = tmp_path / "run"
    proc = smoke_run_with_a_checkpoint(ROOT, workdir)
    shutil.rmtree(workdir)
    _, err = proc.communicate(timeout=300)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert "vanished while the run trained" in lines[0]
    assert not workdir.exists() or not checkpoints.list_checkpoints(str(workdir / "checkpoints"))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_metrics_deleted_under_a_run_stop_it_with_one_line(tmp_path):
    import shutil

    workdir = tmp_path / "run"
    proc = smoke_run_with_a_checkpoint(ROOT, workdir)
    saved = checkpoints.list_checkpoints(str(workdir / "checkpoints"))
    shutil.rmtree(workdir / "metrics")
    _, err = proc.communicate(timeout=300)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert "metrics vanished while the run trained" in lines[0], lines[0]
    assert checkpoints.list_checkpoints(str(workdir / "checkpoints"))[-1] in saved or len(saved) == 0


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_run_whose_lock_file_is_unlinked_stops_in_one_line(tmp_path):
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = tmp_path / "run"
    args = [sys.executable, RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=100000"]
    proc = started_until(args, root, lambda: (run / "metrics" / "train.csv").exists())
    (run / ".lock").unlink()
    out, err = wait_or_kill(proc, 120)
    lines = [line for line in err.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, err
    assert ".lock was removed or replaced while this process trained" in lines[0]
