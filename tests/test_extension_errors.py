"""Every extension mistake a newcomer made from outside is one `error:` line naming the problem and the fix.

The package is written into a folder of the test's own and put on PYTHONPATH, as a user's would be.
"""

import os
import subprocess
import sys
import textwrap

import pytest

from tests.cli import ROOT, RUN, SMOKE

PACKAGE = """
import dataclasses
from typing import ClassVar

import gymnasium as gym
import numpy as np
from dm_control.suite import cartpole

from agents.learning import ActorCriticLearner
from agents.sac.config import SACConfig
from launch.loggers.base import Logger


class NoUpdateLearner(ActorCriticLearner):
    pass


@dataclasses.dataclass(frozen=True)
class NoUpdateConfig(SACConfig):
    LEARNER: ClassVar[str] = "mypkg.bad:NoUpdateLearner"


TaskClass = cartpole.Balance  # A Task class, not a factory of its environment.


def no_environment_kwargs(time_limit=None, random=None):
    return cartpole.balance(time_limit=time_limit, random=random)


def returns_none(time_limit=None, random=None, environment_kwargs=None):
    return None


class _Env(gym.Env):
    def reset(self, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


class NeedsArgument(_Env):
    def __init__(self, size, render_mode=None):
        self.observation_space = gym.spaces.Box(-1, 1, (size,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (1,), np.float32)


def needs_argument_made(render_mode=None):  # The documented way to pass constructor arguments.
    return NeedsArgument(3, render_mode=render_mode)


class DictObservations(_Env):
    def __init__(self, render_mode=None):
        self.observation_space = gym.spaces.Dict({"a": gym.spaces.Box(-1, 1, (2,), np.float32)})
        self.action_space = gym.spaces.Box(-1, 1, (1,), np.float32)


class ImageObservations(_Env):
    def __init__(self, render_mode=None):
        self.observation_space = gym.spaces.Box(0, 255, (8, 8, 3), np.uint8)
        self.action_space = gym.spaces.Box(-1, 1, (1,), np.float32)


class RaisingLogger(Logger):
    def __init__(self, context):
        self.rows = 0

    def write(self, stream, row):
        self.rows += 1
        if self.rows > 2:
            raise RuntimeError("the tracking server is down")
"""

TOP_LEVEL = """
from dm_control.suite import cartpole


def make(time_limit=cartpole._DEFAULT_TIME_LIMIT, random=None, environment_kwargs=None):
    return cartpole.balance(time_limit=time_limit, random=random, environment_kwargs=environment_kwargs)
"""


@pytest.fixture(scope="module")
def outside(tmp_path_factory):
    folder = tmp_path_factory.mktemp("outside")
    (folder / "mypkg").mkdir()
    (folder / "mypkg" / "__init__.py").write_text("")
    (folder / "mypkg" / "bad.py").write_text(textwrap.dedent(PACKAGE))
    (folder / "mytasks.py").write_text(textwrap.dedent(TOP_LEVEL))
    return folder


def _run(outside, tmp_path, *overrides, steps=120):
    env = {**os.environ, "PYTHONPATH": str(outside)}
    args = [RUN, f"--config={SMOKE}", f"--config.workdir={tmp_path / 'run'}", f"--config.num_steps={steps}"]
    args += ["--config.progress=False", *overrides]
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300, cwd=ROOT, env=env)


MISTAKES = [
    (
        "a learner without update",
        ["--config.agent.name=mypkg.bad:NoUpdateConfig"],
        "the learner mypkg.bad:NoUpdateLearner has no update: a learner writes `update(self, batch)`",
    ),
    ("a Task class for a factory", ["--config.env=mypkg.bad:TaskClass"], "names a dm_control Task class"),
    (
        "a factory without environment_kwargs",
        ["--config.env=mypkg.bad:no_environment_kwargs"],
        "add environment_kwargs=None and pass it to control.Environment",
    ),
    (
        "a factory returning None",
        ["--config.env=mypkg.bad:returns_none"],
        "returned NoneType, not a dm_control environment",
    ),
    (
        "a Gymnasium class that needs constructor arguments",
        ["--config.env=mypkg.bad:NeedsArgument"],
        "cannot be made with no arguments (NeedsArgument.__init__() missing 1 required positional argument: 'size')",
    ),
    ("a Dict observation space", ["--config.env=mypkg.bad:DictObservations"], "FlattenObservation"),
    ("image observations", ["--config.env=mypkg.bad:ImageObservations"], "observes images (uint8 (8, 8, 3))"),
    (
        "a misspelt module of a package on PYTHONPATH",
        ["--config.env=mypkg.badd:make"],
        "has no module 'badd' (did you mean mypkg.bad?)",
    ),
    ("a misspelt field set to None", ["--config.time_limt=None"], "(did you mean config.time_limit?)"),
    (
        "a user logger that raises mid-run",
        ["--config.loggers=('csv', 'mypkg.bad:RaisingLogger')", "--config.checkpoint_every=10000"],
        "logger 'mypkg.bad:RaisingLogger' raised RuntimeError: the tracking server is down",
    ),
]


@pytest.mark.slow  # A process each.
@pytest.mark.parametrize("overrides, said", [m[1:] for m in MISTAKES], ids=[m[0] for m in MISTAKES])
def test_an_extension_mistake_is_one_line_naming_the_fix(outside, tmp_path, overrides, said):
    done = _run(outside, tmp_path, *overrides, steps=400)
    lines = [line for line in done.stderr.splitlines() if line.strip() and "WARN" not in line and "warn(" not in line]
    assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), done.stderr
    assert said in lines[0], lines[0]


@pytest.mark.slow
def test_a_logger_that_raises_stops_the_run_with_a_checkpoint_that_resumes_without_it(outside, tmp_path):
    failed = _run(outside, tmp_path, "--config.loggers=('csv', 'mypkg.bad:RaisingLogger')", steps=400)
    assert failed.returncode == 2 and "the run stopped at step 150 with its checkpoint" in failed.stderr
    assert (tmp_path / "run" / "checkpoints" / "ckpt-150.pt").exists()
    resumed = _run(outside, tmp_path, "--config.loggers=('csv',)", steps=400)
    assert resumed.returncode == 0 and "Resumed" in resumed.stdout, resumed.stderr
    steps = [row.split(",")[0] for row in (tmp_path / "run" / "metrics" / "train.csv").read_text().splitlines()[1:]]
    assert steps == [str(50 * i) for i in range(1, 9)]  # Every episode's row, none twice, none missing.


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides",
    [["--config.env=mytasks:make", "--config.time_limit=None"], ["--config.env=mypkg.bad:needs_argument_made"]],
    ids=["a top-level module, the task's own time limit", "constructor arguments"],
)
def test_the_documented_forms_train(outside, tmp_path, overrides):
    done = _run(outside, tmp_path, *overrides, steps=60)
    assert done.returncode == 0, done.stderr
    assert "Done: 60 steps" in done.stdout


def test_time_limit_can_be_unset_from_the_command_line_and_show_says_it_is_a_flag():
    done = subprocess.run(
        [sys.executable, RUN, f"--config={SMOKE}", "--config.time_limit=None", "--show"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    (row,) = [line for line in done.stdout.splitlines() if line.startswith("time_limit ")]
    assert "None (the task's own: 1000 steps)" in row and row.rstrip().endswith("flag"), row
