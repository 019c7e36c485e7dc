"""A trained policy in your own code: `eval.policy.load_policy` reproduces a run's logged evaluation exactly in a
plain dm_control loop and in a plain Gymnasium loop, with the evaluation environment's seed."""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from eval.policy import PolicyError, load_policy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _train(workdir, env: str) -> dict:
    """A smoke run of 200 steps on `env` (50-step episodes, 2 evaluation episodes at step 200); its eval row."""
    flags = [f"--config.env={env}", f"--config.workdir={workdir}", "--config.num_steps=200", "--config.progress=False"]
    done = subprocess.run(
        [sys.executable, "launch/run.py", "--config=configs/smoke.py", *flags],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    with open(os.path.join(workdir, "metrics", "eval.csv")) as f:
        return list(csv.DictReader(f))[-1]


def _as_logged(value: float) -> str:
    """A number as the CSV logger writes it (`launch.loggers.csv`: six significant digits), to compare exactly."""
    from launch.loggers.csv import _format

    return _format(float(value))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_loaded_policy_reproduces_the_logged_evaluation_in_a_plain_dm_control_loop(tmp_path):
    from dm_control import suite

    logged = _train(tmp_path / "run", "dmc:cartpole-swingup")
    policy = load_policy(str(tmp_path / "run"))
    env = suite.load("cartpole", "swingup", task_kwargs={"random": policy.evaluation_seed})
    returns = []
    for _ in range(int(logged["eval_episodes"])):
        timestep, total = env.reset(), 0.0
        for _ in range(policy.time_limit):  # The run's own limit (configs/smoke.py: 50 steps).
            action = policy(timestep.observation)
            assert env.action_spec().minimum <= action.min() and action.max() <= env.action_spec().maximum
            timestep = env.step(action)
            total += float(timestep.reward)
        returns.append(total)
    assert _as_logged(np.mean(returns)) == logged["eval_return_mean"]
    assert _as_logged(np.std(returns)) == logged["eval_return_std"]  # Each episode, not only their mean.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_loaded_policy_reproduces_the_logged_evaluation_in_a_plain_gymnasium_loop(tmp_path):
    import gymnasium

    logged = _train(tmp_path / "run", "gym:InvertedPendulum-v5")
    policy = load_policy(str(tmp_path / "run"))
    env = gymnasium.make("InvertedPendulum-v5", max_episode_steps=policy.time_limit)
    returns, seed = [], policy.evaluation_seed  # Seeded at the first reset only: episodes continue after it.
    for _ in range(int(logged["eval_episodes"])):
        obs, _ = env.reset(seed=seed)
        seed, total, over = None, 0.0, False
        while not over:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += float(reward)
            over = terminated or truncated
        returns.append(total)
    assert _as_logged(np.mean(returns)) == logged["eval_return_mean"]
    assert _as_logged(np.std(returns)) == logged["eval_return_std"]  # Each episode, not only their mean.
    batch = policy.batch(np.stack([obs, obs]))
    assert batch.shape == (2, 1) and np.array_equal(batch[0], policy(obs))  # The batched form agrees.


def test_a_path_without_a_policy_is_one_line(tmp_path):
    with pytest.raises(PolicyError) as caught:
        load_policy(str(tmp_path))
    assert "\n" not in str(caught.value) and str(tmp_path) in str(caught.value)
