"""Stops by signal: a run stopped mid-evaluation or by SIGHUP checkpoints and resumes as if never stopped."""

import os
import signal
import subprocess
import sys
import time

import pytest

from tests.cli import ROOT, RUN, cli, wait_or_kill


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "sig,code,num_steps",
    [(signal.SIGINT, 130, 400), (signal.SIGTERM, 143, 200)],
    ids=["SIGINT-mid-run", "SIGTERM-final"],
)
def test_a_stop_during_an_evaluation_ends_it_checkpoints_and_exits_non_zero(tmp_path, sig, code, num_steps):
    """An evaluation of many episodes is abandoned within a step of the signal, not finished first; the
    resumed run redoes it at the step it was due, as the run never stopped would have: an evaluation on the
    way (step 200 of 400), or the final one (step 200 of 200), which the rerun does once and then finishes."""
    workdir = tmp_path / "run"
    cmd = [RUN, "--config=configs/smoke.py", f"--config.workdir={workdir}", "--config.progress=False"]
    cmd += [f"--config.num_steps={num_steps}", "--config.eval_every=200", "--config.eval_episodes=300"]
    proc = subprocess.Popen([sys.executable, *cmd], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Step 200's evaluation (300 episodes of 50 steps, seconds) starts once the training rows of step 200 are written.
    train_csv = workdir / "metrics" / "train.csv"
    deadline = time.time() + 300
    while time.time() < deadline and not (train_csv.exists() and "\n200," in train_csv.read_text()):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(sig)
    start = time.time()
    out, err = proc.communicate(timeout=300)
    assert time.time() - start < 30, "the evaluation ran on after the signal"
    assert proc.returncode == code, out + err
    assert f"Stopped by {sig.name} at step 200" in out and "Done:" not in out, out
    assert (
        not (workdir / "metrics" / "eval.csv").exists()
        or "\n200," not in (workdir / "metrics" / "eval.csv").read_text()
    )
    # Resumed: step 200's evaluation is done first, at step 200 (no row was written for the abandoned one).
    again = cli(*cmd)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "Done:" in again.stdout, again.stdout
    # The abandoned evaluation was never written, so nothing of the history is missing: no warning says so.
    assert "was lost" not in again.stdout + again.stderr, again.stdout + again.stderr
    steps = [line.split(",")[0] for line in (workdir / "metrics" / "eval.csv").read_text().splitlines()[1:]]
    assert steps == [str(s) for s in range(200, num_steps + 1, 200)], steps


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_sighup_stops_a_run_with_a_checkpoint(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = tmp_path / "run"
    args = [sys.executable, RUN, "--config=configs/smoke.py", f"--config.workdir={run}", "--config.num_steps=100000"]
    proc = subprocess.Popen(args, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (run / "metrics" / "train.csv").exists() and time.time() < deadline:
        time.sleep(0.5)
    time.sleep(2)
    proc.send_signal(signal.SIGHUP)
    out, err = wait_or_kill(proc, 120)
    assert proc.returncode == 129, err  # 128 + SIGHUP's 1: stopped, not finished.
    assert "Stopped by SIGHUP" in out and list((run / "checkpoints").glob("ckpt-*.pt")), out
