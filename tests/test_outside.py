"""Tasks and agents from a package outside the repository, named by import path as Gymnasium's `entry_point`:
trained, resumed, rendered and run in a sweep cell with no file of the repository edited."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TASKS = '''
from dm_control import suite


def swingup(time_limit=None, random=None, environment_kwargs=None):
    """cartpole-swingup as a task factory of the suite's signature, from outside the repository."""
    task_kwargs = {"random": random, **({"time_limit": time_limit} if time_limit is not None else {})}
    return suite.load("cartpole", "swingup", task_kwargs=task_kwargs, environment_kwargs=environment_kwargs)
'''

GYM_TASKS = '''
from gymnasium.envs.classic_control.pendulum import PendulumEnv


class MyPendulum(PendulumEnv):
    """A Gymnasium environment class of the user's own."""
'''

AGENT = '''
import dataclasses
from typing import ClassVar

from agents.config import check, finite
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner


@dataclasses.dataclass(frozen=True)
class BonusConfig(SACConfig):
    """SAC with a field of its own."""

    bonus: float = 0.0

    LEARNER: ClassVar[str] = "my_pkg.agent:BonusLearner"

    def validate(self) -> None:
        super().validate()
        check(finite(self.bonus), "bonus", "a finite number", self.bonus)


class BonusLearner(SACLearner):
    """SAC's learner, reached through the path."""
'''

AGENT_PATH = "my_pkg.agent:BonusConfig"
TASK_PATH = "my_pkg.tasks:swingup"


@pytest.fixture
def plugins(tmp_path):
    package = tmp_path / "plugins" / "my_pkg"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "tasks.py").write_text(TASKS)
    (package / "gym_tasks.py").write_text(GYM_TASKS)
    (package / "agent.py").write_text(AGENT)
    return tmp_path / "plugins"


def _run(plugins, *args, timeout=300):
    env = {**os.environ, "PYTHONPATH": str(plugins)}
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _train(plugins, workdir, steps, *extra):
    return _run(
        plugins,
        "launch/run.py",
        "--config=configs/smoke.py",
        f"--config.env={TASK_PATH}",
        f"--config.agent.name={AGENT_PATH}",
        "--config.agent.bonus=0.5",
        f"--config.workdir={workdir}",
        f"--config.num_steps={steps}",
        *extra,
    )


def test_a_task_and_an_agent_from_outside_train_resume_and_render(plugins, tmp_path):
    workdir = tmp_path / "run"
    first = _train(plugins, workdir, 200)
    assert first.returncode == 0, first.stderr
    saved = json.loads((workdir / "config.json").read_text())
    assert saved["env"] == TASK_PATH and saved["agent"]["name"] == AGENT_PATH and saved["agent"]["bonus"] == 0.5
    again = _train(plugins, workdir, 400)  # The same command, longer: resumed from the config's paths alone.
    assert again.returncode == 0 and "Resumed" in again.stdout, again.stderr
    rows = (workdir / "metrics" / "eval.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["200", "400"]
    out = tmp_path / "v.mp4"
    video = _run(plugins, "eval/render.py", "--ckpt", str(workdir), "--max-steps", "5", "--out", str(out))
    assert video.returncode == 0 and out.stat().st_size > 0, video.stderr
    shown = _run(plugins, "launch/run.py", "--config=configs/smoke.py", f"--config.agent.name={AGENT_PATH}", "--show")
    assert shown.returncode == 0 and "agent.bonus" in shown.stdout, shown.stderr


def test_a_gymnasium_environment_class_from_outside_trains(plugins, tmp_path):
    done = _run(
        plugins,
        "launch/run.py",
        "--config=configs/smoke.py",
        "--config.env=my_pkg.gym_tasks:MyPendulum",
        f"--config.workdir={tmp_path / 'run'}",
        "--config.num_steps=200",
    )
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(
    "flag, said",
    [
        ("--config.agent.name=no_such_pkg.agent:X", "agent.name 'no_such_pkg.agent:X': module 'no_such_pkg.agent'"),
        ("--config.agent.name=my_pkg.agent:Missing", "my_pkg.agent has no 'Missing'"),
        ("--config.env=no_such_pkg.tasks:walker", "env 'no_such_pkg.tasks:walker': module 'no_such_pkg.tasks'"),
    ],
)
def test_a_path_that_cannot_be_imported_is_one_line_naming_it_and_the_pythonpath(plugins, tmp_path, flag, said):
    done = _run(plugins, "launch/run.py", "--config=configs/smoke.py", flag, f"--config.workdir={tmp_path / 'r'}")
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and said in lines[0], done.stderr
    if "module" in said:
        assert f"PYTHONPATH={plugins}" in lines[0]


@pytest.mark.xdist_group("ray")
def test_a_sweep_cell_trains_a_task_and_an_agent_from_outside(plugins, tmp_path):
    sweep_file = tmp_path / "sweep.py"
    sweep_file.write_text(
        "from ml_collections import config_dict\n\n\ndef get_config():\n    return config_dict.ConfigDict({"
        f"'base': 'configs/smoke.py', 'envs': ['{TASK_PATH}'], 'seeds': [0], "
        "'arms': {'bonus': {'config': 'sac', 'overrides': {'agent': "
        f"{{'name': '{AGENT_PATH}', 'bonus': 0.5}}}}}}}}, "
        "'overrides': {'num_steps': 200, 'eval_every': 100, 'checkpoint_every': 100}})\n"
    )
    done = _run(plugins, "launch/sweep.py", f"--sweep={sweep_file}", f"--dir={tmp_path / 'out'}", timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    cell = tmp_path / "out" / TASK_PATH.replace(":", "_") / "bonus" / "seed0"
    assert json.loads((cell / "cell.json").read_text())["steps"] == 200
    assert json.loads((cell / "config.json").read_text())["agent"]["bonus"] == 0.5
