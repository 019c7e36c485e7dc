"""Non-finite values: the finiteness guard on losses and weights, the environment's door on rewards and observations;
either stops the run in one line naming the checkpoint kept."""

import os
import re

import numpy as np
import pytest
import torch

import environments
from agents import registry
from environments import dmc
from launch.training import checkpoints
from launch.training.guard import NonFiniteError
from launch.training.train import EVAL_SEED_OFFSET, train
from tests.cli import RUN, SMOKE, cli, one_line_error
from tests.fakes import smoke_config

NAN_AGENT = "tests.nan_agent:NaNAtUpdateConfig"


def _corrupting(monkeypatch, role, what, value, at_call):
    """Makes the `role` environments ('training' or 'evaluation') return `value` as their `what` at a step."""
    make = environments.make

    def corrupted_make(name, seed=0, **kwargs):
        env = make(name, seed=seed, **kwargs)
        if (seed >= EVAL_SEED_OFFSET) == (role == "evaluation"):
            original, calls = env._step_task, [0]

            def step_task(action):
                obs, reward, terminated, truncated = original(action)
                calls[0] += 1
                if calls[0] == at_call:
                    if what == "reward":
                        reward = value
                    else:
                        obs = obs.copy()
                        obs[0] = value
                return obs, reward, terminated, truncated

            env._step_task = step_task
        return env

    monkeypatch.setattr("launch.training.train.environments.make", corrupted_make)


def _patched_step(monkeypatch, bad, after: int):
    """The DMC training task's step returns `bad(obs, reward)` from its `after`-th call on."""
    from environments.dmc import DMCEnvironment

    original, calls, training = DMCEnvironment._step_task, [0], []

    def step(self, action):
        obs, reward, terminated, truncated = original(self, action)
        training[:] = training or [self]  # The training environment steps first; evaluation's are not counted.
        calls[0] += self is training[0]
        if self is training[0] and calls[0] >= after:
            obs, reward = bad(obs, reward)
        return obs, reward, terminated, truncated

    monkeypatch.setattr(DMCEnvironment, "_step_task", step)


def test_a_nan_stops_the_run_names_the_step_and_keeps_the_last_good_checkpoint(tmp_path, monkeypatch):
    monkeypatch.setitem(registry.AGENTS, "nan_at_update", NAN_AGENT)
    config = smoke_config(tmp_path, checkpoint_every=50, **{"agent.name": "nan_at_update", "agent.nan_at_update": 250})
    with pytest.raises(NonFiniteError) as info:
        train(config)
    # Updates start once replay holds 32 transitions (step 32): update 250 is at step 281.
    assert "critic_loss became nan at step 281" in str(info.value)
    # README's promise, said where it matters: which checkpoint a resume starts from.
    assert re.search(r"the last good one, \S*ckpt-250\.pt, is kept", str(info.value)), info.value
    latest = os.path.realpath(tmp_path / "run" / "checkpoints" / "latest")
    assert os.path.basename(latest) == "ckpt-250.pt"  # The last checkpoint (every 50 steps) before the NaN.
    state = checkpoints.load(latest)
    weights = state["agent"]["learner"]
    assert all(t.isfinite().all() for net in ("policy", "critic") for t in weights[net].values())
    assert len(checkpoints.list_checkpoints(str(tmp_path / "run" / "checkpoints"))) == 2


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_nan_error_is_one_line_from_the_command_line(tmp_path):
    code = (
        "import sys; sys.argv[0] = 'run.py'; from agents import registry; "
        f"registry.AGENTS['nan_at_update'] = {NAN_AGENT!r}; "
        "import runpy; runpy.run_path('launch/run.py', run_name='__main__')"
    )
    workdir = tmp_path / "run"
    done = cli(
        "-c",
        code,
        f"--config={SMOKE}",
        f"--config.workdir={workdir}",
        "--config.agent.name=nan_at_update",
        "--config.agent.nan_at_update=100",
    )
    one_line_error(done, "critic_loss became nan at step 131")
    assert "there is no earlier checkpoint to keep" in done.stderr, done.stderr  # The first one is at step 200.


def test_the_guard_warns_once_when_a_loss_diverges_and_stops_at_inf():
    from launch.training.guard import FinitenessGuard

    seen = []
    guard = FinitenessGuard(list, warn=seen.append)
    guard.check_metrics({"critic_loss": torch.tensor(3e12), "q": torch.tensor(1.0)}, 10)
    guard.check_metrics({"critic_loss": torch.tensor(5e12), "q": torch.tensor(1.0)}, 11)
    assert seen == ["warning: critic_loss is 3e+12 at step 10: the run is diverging."]
    with pytest.raises(NonFiniteError, match="q became inf at step 12"):
        guard.check_metrics({"critic_loss": torch.tensor(1.0), "q": torch.tensor(float("inf"))}, 12)


@pytest.mark.parametrize(
    "role,what,value,at_call",
    [
        ("training", "reward", float("nan"), 150),
        ("training", "observation", float("inf"), 150),
        ("evaluation", "reward", float("nan"), 30),
        ("evaluation", "observation", float("-inf"), 30),
    ],
)
def test_a_non_finite_number_from_an_environment_stops_the_run_at_the_door(
    tmp_path, monkeypatch, role, what, value, at_call
):
    _corrupting(monkeypatch, role, what, value, at_call)
    config = smoke_config(tmp_path, num_steps=400, checkpoint_every=100, eval_every=200)
    with pytest.raises(NonFiniteError) as info:
        train(config)
    message = str(info.value)
    assert f"the {role} environment: dmc:cartpole-swingup returned a non-finite {what}" in message
    assert "at training step" in message and "\n" not in message
    run = tmp_path / "run"
    latest = os.path.basename(os.path.realpath(run / "checkpoints" / "latest"))
    assert latest in ("ckpt-100.pt", "ckpt-200.pt")  # The last good checkpoint stays; none of the bad state.
    for name in ("train.csv", "eval.csv"):
        path = run / "metrics" / name
        assert not path.exists() or "nan" not in path.read_text() and "inf" not in path.read_text()


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_the_door_is_one_line_from_the_command_line(tmp_path):
    code = "\n".join(
        [
            "import runpy, sys",
            "from environments import dmc",
            "original, calls = dmc.DMCEnvironment._step_task, [0]",
            "def step_task(self, action):",
            "    obs, reward, terminated, truncated = original(self, action)",
            "    calls[0] += 1",
            "    return obs, float('nan') if calls[0] == 20 else reward, terminated, truncated",
            "dmc.DMCEnvironment._step_task = step_task",
            f"sys.argv = ['run.py', '--config=configs/smoke.py', '--config.workdir={tmp_path}/run', "
            "'--config.progress=False']",
            f"runpy.run_path('{RUN}', run_name='__main__')",
        ]
    )
    done = cli("-c", code)
    one_line_error(
        done,
        "the training environment: dmc:cartpole-swingup returned a non-finite reward (nan) at step 20",
        warnings=True,
    )


def test_dmc_reset_is_checked_too(monkeypatch):
    env = environments.make("dmc:cartpole-swingup", seed=0)
    original = dmc.DMCEnvironment._reset_task
    monkeypatch.setattr(dmc.DMCEnvironment, "_reset_task", lambda self: original(self) * np.nan)
    with pytest.raises(environments.NonFiniteStep, match="non-finite observation .* at step 0"):
        env.reset()


@pytest.mark.parametrize(
    "bad, after, said",
    [
        (lambda o, r: (o, float("nan")), 50, "there is no earlier checkpoint to keep"),
        (lambda o, r: (o, float("nan")), 250, "the last good one, .*ckpt-200.pt, is kept"),
        (lambda o, r: (np.concatenate([o, o[:1]]), r), 50, r"observation of shape \(6,\) .* spec says \(5,\)"),
    ],
)
def test_a_bad_step_at_the_door_says_whether_a_checkpoint_is_kept(tmp_path, monkeypatch, bad, after, said):
    from launch.training.guard import NonFiniteError
    from launch.training.train import train
    from tests.fakes import smoke_config

    _patched_step(monkeypatch, bad, after)
    with pytest.raises(NonFiniteError, match=said):
        train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200))
