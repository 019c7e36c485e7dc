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
    """The package, and the agent registry as it was after the test (an agent imported by path stays known to its
    process, which other tests in it must not see)."""
    from agents import registry

    before = (dict(registry._FROM_PATHS), dict(registry._LEARNERS))
    yield _package(tmp_path)
    registry._FROM_PATHS.clear()
    registry._FROM_PATHS.update(before[0])
    registry._LEARNERS.clear()
    registry._LEARNERS.update(before[1])


def _package(tmp_path):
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


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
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


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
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


@pytest.mark.slow  # Starts a local Ray.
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


DROQ = '''
import dataclasses
import math
from typing import ClassVar

import torch
import torch.nn.functional as F

from agents.learning import per_seed_mean, policy_metrics
from agents.networks import EnsembleCritic
from agents.sac import losses
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner


@dataclasses.dataclass(frozen=True)
class DroQConfig(SACConfig):
    """DroQ (Hiraoka et al. 2022): critics with dropout and layer norm, several updates a step, the actor every k-th."""

    dropout: float = 0.01
    actor_every: int = 5

    LEARNER: ClassVar[str] = "my_pkg.droq:DroQLearner"


class DropoutCritic(EnsembleCritic):
    """The ensemble critic with layer norm and dropout on its input, the dropout mask from the learner's noise."""

    def __init__(self, *args, dropout=0.01, **kwargs):
        super().__init__(*args, **kwargs)
        self.cut = -math.sqrt(2) * torch.erfinv(torch.tensor(2 * dropout - 1)).item()  # P(normal > cut) = dropout.
        self.noise = None

    def forward(self, obs, action):
        k, *batch, _ = obs.shape
        x = F.layer_norm(torch.cat([obs, action.expand(*obs.shape[:-1], -1)], -1), (obs.shape[-1] + action.shape[-1],))
        if self.noise is not None:  # A fresh mask every call: noise that differs from update to update.
            keep = self.noise.normal(x.shape, x) <= self.cut
            x = x * keep / (1 - 0.01)
        return super().forward(x[..., : obs.shape[-1]], x[..., obs.shape[-1] :])


class DroQLearner(SACLearner):
    """SAC's update with the actor, alpha and their draws only every `actor_every`-th update."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.critic.noise = self.target_critic.noise = self.noise
        self.actor_turn = True

    @classmethod
    def make_critic(cls, obs_dim, action_dim, config, num_seeds=1, generators=None):
        return DropoutCritic(
            obs_dim, action_dim, config.hidden, config.num_critics, num_seeds, generators, dropout=config.dropout
        )

    def schedule(self):
        self.actor_turn = self.num_updates % self.config.actor_every == 0

    def update(self, batch):
        b = batch.obs.shape[1]
        alpha = self.alpha[:, None]
        pi = self.policy(torch.cat([batch.obs, batch.next_obs], 1))
        here, there = pi.split(b)
        next_q = self.target_critic(batch.next_obs.unsqueeze(1), there.action.detach())
        y = losses.critic_target(
            batch.reward, batch.discount, next_q, there.log_prob.detach(), alpha=alpha, gamma=self.gamma
        )
        q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)
        actor_loss = torch.zeros_like(critic_loss)
        if self.actor_turn:  # Its critic pass draws a dropout mask the other updates do not.
            q_pi = self.frozen_critic_q(batch.obs.unsqueeze(1), here.action)
            actor_loss = losses.actor_loss(q_pi, here.log_prob, alpha=alpha)
            self.actor_step(actor_loss)
            self.alpha_step(-here.log_prob.mean(1))
        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": per_seed_mean(-here.log_prob.mean(1)),
            "alpha": alpha[:, 0],
            "q": per_seed_mean(q),
            **policy_metrics(here.mean, here.log_std),
        }
'''


def _droq_run(plugins, tmp_path, name, steps, compile_, monkeypatch):
    import torch

    from launch.training import checkpoints
    from launch.training.train import train
    from tests.fakes import smoke_config

    (plugins / "my_pkg" / "droq.py").write_text(DROQ)
    monkeypatch.syspath_prepend(str(plugins))
    config = smoke_config(
        tmp_path / name,
        num_steps=steps,
        eval_every=steps,
        checkpoint_every=150,
        compile=compile_,
        **{"agent.name": "my_pkg.droq:DroQConfig", "agent.updates_per_step": 5.0, "start_steps": 100},
    )
    train(config)
    latest = checkpoints.list_checkpoints(str(tmp_path / name / "run" / "checkpoints"))[-1]
    return torch.load(latest, weights_only=True)["agent"]["learner"]


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_droq_from_outside_trains_compiled_and_eager_to_equal_generator_states_and_resumes_exactly(
    plugins, tmp_path, monkeypatch, capsys
):
    """Dropout noise on every critic pass and an actor every 5th update (5 updates a step): the compiled update
    keys its tape per branch (`actor_turn`), so it draws what the eager one draws; nothing falls back."""
    import torch

    compiled = _droq_run(plugins, tmp_path, "compiled", 300, True, monkeypatch)
    eager = _droq_run(plugins, tmp_path, "eager", 300, False, monkeypatch)
    assert "warning: the compiled update failed" not in capsys.readouterr().err
    assert compiled["num_updates"] == eager["num_updates"] > 500
    for mine, theirs in zip(compiled["noise"], eager["noise"]):
        assert torch.equal(mine, theirs)  # The same draws, in the same order, on both paths.
    # Killed at its checkpoint of step 150 (its later files removed) and resumed: the same as straight through.
    import shutil

    from launch.training import checkpoints
    from launch.training.train import train
    from tests.fakes import smoke_config

    run = tmp_path / "eager" / "run"
    shutil.copytree(run, tmp_path / "resumed" / "run")
    for path in checkpoints.list_checkpoints(str(tmp_path / "resumed" / "run" / "checkpoints"))[1:]:
        os.remove(path)
    latest = tmp_path / "resumed" / "run" / "checkpoints" / "latest"
    latest.unlink()
    latest.symlink_to("ckpt-150.pt")
    config = smoke_config(
        tmp_path / "resumed",
        num_steps=300,
        eval_every=300,
        checkpoint_every=150,
        compile=False,
        **{"agent.name": "my_pkg.droq:DroQConfig", "agent.updates_per_step": 5.0, "start_steps": 100},
    )
    train(config)
    again = torch.load(
        checkpoints.list_checkpoints(str(tmp_path / "resumed" / "run" / "checkpoints"))[-1], weights_only=True
    )["agent"]["learner"]
    for key in ("policy", "critic"):
        for name, value in eager[key].items():
            assert torch.equal(value, again[key][name]), (key, name)
