"""Memory: a group too large for the machine is refused before it allocates, by an estimate that matches."""

import time

import pytest

from launch.training.resolve import ConfigError
from launch.training.train import train
from tests.fakes import smoke_config


def test_a_group_too_large_for_the_machines_memory_is_refused_before_it_allocates(tmp_path):
    fits = r"num_seeds=1000 needs about [\d.]+ GiB \([\d.]+ GiB of replay .* agent.replay_size=1000000"
    with pytest.raises(ConfigError, match=fits):
        train(smoke_config(tmp_path, num_steps=1_000_000, num_seeds=1000, **{"agent.replay_size": 1_000_000}))


def test_the_replays_memory_estimate_is_what_it_allocates():
    from agents.replay import ReplayBuffer

    replay = ReplayBuffer(500, 7, 3, seeds=(0, 1, 2))
    assert ReplayBuffer.bytes_for(500, 7, 3, 3) == replay.nbytes


def test_a_huge_num_seeds_is_refused_before_its_environments_are_built(tmp_path):
    """A small replay fits; 100,000 seeds' environments and networks do not: counted from the first seed."""

    from launch.training.resolve import ConfigError
    from launch.training.train import train
    from tests.fakes import smoke_config

    start = time.perf_counter()
    with pytest.raises(ConfigError, match=r"num_seeds=100000 needs about [\d.]+ GiB .* MiB a seed for its two env"):
        train(smoke_config(tmp_path, num_steps=1000, num_seeds=100_000, **{"agent.replay_size": 1000}))
    assert time.perf_counter() - start < 60  # One seed's environments built, not 100,000.
