"""Thread counts: a resume with another count says it is not bit for bit, and more threads than cores is warned."""

import os

import pytest
import torch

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
