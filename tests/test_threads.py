"""Thread counts: 0 takes the cores free, a resume with another count says it is not bit for bit, and more threads
than cores is warned."""

import json
import os
import subprocess
import sys
import time

import pytest
import torch

from launch.training import threads
from launch.training.train import train
from tests.fakes import smoke_config


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_resume_with_another_thread_count_says_it_is_not_bit_for_bit(tmp_path, capsys):
    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200, threads=1))
    capsys.readouterr()
    train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200, threads=2))
    out = capsys.readouterr().out
    assert "Resuming with threads=2 (was 1): the run goes on, but not bit for bit" in out, out


def test_threads_beyond_the_machines_cores_are_warned_and_the_callers_count_is_restored(tmp_path, capsys):
    before, many = torch.get_num_threads(), (os.cpu_count() or 1) + 1
    train(smoke_config(tmp_path, num_steps=200, eval_every=200, checkpoint_every=200, threads=many))
    out = capsys.readouterr().out
    assert f"warning: threads={many} is more than this machine's {os.cpu_count()} CPU cores" in out, out
    # Left at `many`, every later test in this process would run oversubscribed (one ran 100x slower so).
    assert torch.get_num_threads() == before


@pytest.mark.parametrize(
    ("busy", "usable", "default", "taken"),
    [
        (0.0, 2, 2, 2),  # An idle machine: torch's count, which alone is 1.5x one thread's rate here.
        (1.0, 2, 2, 1),  # One core held by another process: one thread (2.1x torch's 2 threads beside it).
        (0.4, 2, 2, 2),  # Under half a core held: not counted busy.
        (0.5, 2, 2, 1),  # Half a core or more: counted.
        (2.0, 2, 2, 1),  # Every core held: still one thread.
        (0.0, 8, 4, 4),  # Never more than torch's own count (OMP_NUM_THREADS, affinity).
        (3.0, 8, 8, 5),
        (None, 2, 2, 2),  # Where the machine's load cannot be read: torch's count.
    ],
)
def test_threads_zero_takes_one_a_free_core(busy, usable, default, taken):
    assert threads.free_threads(busy, usable, default) == taken


def test_busy_cores_is_the_held_share_of_every_core_over_the_sample():
    samples = iter([(100.0, 400.0), (150.0, 500.0)])  # 50 of 100 jiffies busy across the two CPUs.
    assert threads.busy_cores({0, 1}, lambda cpus: next(samples), wait=0.0) == pytest.approx(1.0)
    assert threads.busy_cores({0, 1}, lambda cpus: None, wait=0.0) is None
    # Only the CPUs this process may use are read: load on the machine's others takes no core of its own.
    assert threads.cpu_times(set()) is None
    assert threads.cpu_times(threads.usable_cpus()) is not None or not os.path.exists("/proc/stat")


def test_an_explicit_count_is_kept_and_zero_is_recorded_as_the_count_taken(tmp_path):
    assert threads.choose(3, default=2) == 3
    summary = train(smoke_config(tmp_path, num_steps=100, eval_every=100, checkpoint_every=100, threads=0))
    with open(os.path.join(summary["workdir"], "config.json")) as f:
        recorded = json.load(f)["threads"]
    assert 1 <= recorded <= torch.get_num_threads()  # What ran, so a resume with another count is told.


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs a core to leave free")
def test_beside_a_process_that_holds_a_core_zero_leaves_that_core_to_it_and_says_so(tmp_path, capsys):
    before = torch.get_num_threads()
    spin = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)  # Past its start-up.
        usable = len(threads.usable_cpus())
        assert threads.choose(0, default=usable) <= usable - 1
        torch.set_num_threads(usable)
        train(smoke_config(tmp_path, num_steps=100, eval_every=100, checkpoint_every=100, threads=0))
        out = capsys.readouterr().out
        assert f"of {usable}, one for each core no other process held at the start" in out, out
    finally:
        torch.set_num_threads(before)
        spin.kill()
        spin.wait()
