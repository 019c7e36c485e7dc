"""Adding an agent (a folder under `agents/`) or a logger (a file in `launch/loggers/`) is that plus one
registry line, and a dm_control task is one file, as WORKSPACE.md says.

A copy of the project gains `agents/toy/` (a deterministic-policy actor-critic with
its own config field and its own policy class) and one line in `agents/registry.py`,
and `environments/tasks/slider.py` (a task with its MJCF inline); nothing in
`launch/`, `configs/` or `eval/` changes. The toy agent then trains on the new task
from the command line with its field overridden, resumes, and renders it.
"""

import json
import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TOY_CONFIG = '''
import dataclasses
from typing import ClassVar

from agents.config import ActorCriticConfig, check, finite


@dataclasses.dataclass(frozen=True)
class ToyConfig(ActorCriticConfig):
    """A deterministic policy with Gaussian exploration noise (its own field)."""

    exploration_noise: float = 0.1

    LEARNER: ClassVar[str] = "agents.toy.learner:ToyLearner"

    def validate(self) -> None:
        super().validate()
        check(finite(self.exploration_noise) and self.exploration_noise >= 0, "exploration_noise", ">= 0",
              self.exploration_noise)
'''

TOY_LEARNER = """
import torch

from agents.learning import ActorCriticLearner
from agents.networks import EnsembleMLP


class DeterministicPolicy(torch.nn.Module):
    def __init__(self, obs_dim, action_dim, hidden, noise, num_seeds, generators):
        super().__init__()
        self.net = EnsembleMLP(num_seeds, [obs_dim, *hidden, action_dim], generators)  # One MLP per seed.
        self.num_seeds = num_seeds
        self.exploration = noise

    def forward(self, obs):  # [K, M, D] -> [K, M, A]
        return torch.tanh(self.net(obs))

    @torch.no_grad()
    def act(self, obs, deterministic):  # [K, D] -> [K, A]
        action = self(obs.unsqueeze(1))[:, 0]
        if not deterministic:
            action = (action + self.exploration * torch.randn_like(action)).clamp(-1.0, 1.0)
        return action


class ToyLearner(ActorCriticLearner):
    @classmethod
    def make_policy(cls, obs_dim, action_dim, config, num_seeds=1, generators=None):
        return DeterministicPolicy(obs_dim, action_dim, config.hidden, config.exploration_noise, num_seeds, generators)

    def update(self, batch):  # [K, B, ...]: each loss per seed, [K].
        with torch.no_grad():
            next_q = self.target_critic(batch.next_obs, self.policy(batch.next_obs)).min(1).values
            y = batch.reward + self.gamma * batch.discount * next_q
        q = self.critic(batch.obs, batch.action)
        critic_loss = (q - y.unsqueeze(1)).square().mean(-1).sum(-1)
        self.critic_step(critic_loss)
        actor_loss = -self.frozen_critic_q(batch.obs, self.policy(batch.obs)).mean(-1)
        self.actor_step(actor_loss)
        self.update_targets()
        toy_metric = q.mean((1, 2)).detach()
        return {"critic_loss": critic_loss.detach(), "actor_loss": actor_loss.detach(), "toy_metric": toy_metric}
"""


REDQ_CONFIG = '''
import dataclasses
from typing import ClassVar

from agents.config import check
from agents.sac.config import SACConfig


@dataclasses.dataclass(frozen=True)
class REDQConfig(SACConfig):
    """REDQ (Chen et al. 2021): an ensemble of critics; each target takes the minimum over a random subset."""

    num_critics: int = 5
    target_subset: int = 2

    LEARNER: ClassVar[str] = "agents.redq.learner:REDQLearner"

    def validate(self) -> None:
        super().validate()
        check(1 <= self.target_subset <= self.num_critics, "target_subset", "in [1, num_critics]", self.target_subset)
'''

REDQ_LEARNER = """
import torch

from agents.learning import per_seed_mean
from agents.sac import losses
from agents.sac.learner import SACLearner


class REDQLearner(SACLearner):
    def update(self, batch):  # [K, B, ...]; the critic ensemble is [K, J, ...] with J = num_critics.
        alpha = self.alpha[:, None]
        here, there = self.policy(torch.cat([batch.obs, batch.next_obs], 1)).split(batch.obs.shape[1])
        next_q = self.target_critic(batch.next_obs.unsqueeze(1), there.action.detach())  # [K, J, 1, B]
        # A random subset of each seed's J target critics, drawn from that seed's own noise.
        pick = self.noise.normal(next_q.shape[:2], next_q).argsort(-1)[:, : self.config.target_subset]
        subset = next_q.gather(1, pick[:, :, None, None].expand(-1, -1, *next_q.shape[2:]))
        y = losses.critic_target(
            batch.reward, batch.discount, subset, there.log_prob.detach(), alpha=alpha, gamma=self.gamma
        )
        q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)
        q_pi = self.frozen_critic(batch.obs.unsqueeze(1), here.action).mean(1)  # The ensemble's mean.
        actor_loss = losses.actor_loss(q_pi, here.log_prob, alpha=alpha)
        self.actor_step(actor_loss)
        self.alpha_step(-here.log_prob.mean(1))
        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "q": per_seed_mean(q),
            "q_spread": q.detach().std(1).mean(-1),
        }
"""


SLIDER_TASK = '''
"""A cart on a rail that must stop on a target: a one-file task, its MJCF inline."""

import collections

from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards

DOMAIN = "slider"
SUITE = containers.TaggedTasks()

MJCF = """
<mujoco model="slider">
  <option timestep="0.02"/>
  <worldbody>
    <light pos="0 0 1"/>
    <camera name="side" pos="0 -1 0.3" xyaxes="1 0 0 0 0.3 1"/>
    <geom name="floor" type="plane" size="1 1 0.1" rgba=".3 .3 .3 1"/>
    <body name="cart" pos="0 0 0.05">
      <joint name="x" type="slide" axis="1 0 0" range="-0.5 0.5" limited="true" damping="1"/>
      <geom name="cart" type="box" size="0.05 0.05 0.05" mass="1" rgba=".8 .2 .2 1"/>
    </body>
    <geom name="target" type="sphere" size="0.03" pos="0.2 0 0.05" contype="0" conaffinity="0"/>
  </worldbody>
  <actuator><motor joint="x" gear="1" ctrlrange="-1 1" ctrllimited="true"/></actuator>
</mujoco>
"""


@SUITE.add("custom")
def reach(time_limit=2, random=None, environment_kwargs=None):
    physics = mujoco.Physics.from_xml_string(MJCF)
    return control.Environment(physics, Reach(random=random), time_limit=time_limit, **(environment_kwargs or {}))


class Reach(base.Task):
    def initialize_episode(self, physics):
        physics.named.data.qpos["x"] = self.random.uniform(-0.4, 0.4)
        super().initialize_episode(physics)

    def get_observation(self, physics):
        x = physics.named.data.qpos["x"]  # A 1-vector, as observations are arrays.
        return collections.OrderedDict(position=x.copy(), velocity=physics.velocity(), to_target=0.2 - x)

    def get_reward(self, physics):
        return float(rewards.tolerance(abs(0.2 - physics.named.data.qpos["x"][0]), bounds=(0, 0.05), margin=0.3))
'''


@pytest.fixture(scope="module")
def project_with_toy(tmp_path_factory):
    copy = tmp_path_factory.mktemp("project") / "repo"
    ignore = shutil.ignore_patterns(".venv", ".git", "runs", "results", "__pycache__", "tests")
    shutil.copytree(ROOT, copy, ignore=ignore)
    for name, config, learner, cls in (
        ("toy", TOY_CONFIG, TOY_LEARNER, "ToyConfig"),
        ("redq", REDQ_CONFIG, REDQ_LEARNER, "REDQConfig"),
    ):
        folder = copy / "agents" / name
        folder.mkdir()
        (folder / "__init__.py").write_text(f'"""The {name} agent."""\n')
        (folder / "config.py").write_text(config)
        (folder / "learner.py").write_text(learner)
        registry = copy / "agents" / "registry.py"
        text = registry.read_text()
        anchor = '    "sac": "agents.sac.config:SACConfig",\n'
        assert anchor in text
        registry.write_text(text.replace(anchor, anchor + f'    "{name}": "agents.{name}.config:{cls}",\n'))
    (copy / "environments" / "tasks" / "slider.py").write_text(SLIDER_TASK)  # One file, nothing else.
    return copy


def _run(project, *args):
    return subprocess.run([sys.executable, *args], cwd=project, capture_output=True, text=True, timeout=300)


def _assert_renders(project, workdir: str, out: str) -> None:
    """`eval/render.py` writes a short video of `workdir`'s latest checkpoint to `out`."""
    video = _run(
        project,
        "eval/render.py",
        "--ckpt",
        workdir,
        "--max-steps",
        "5",
        "--width",
        "64",
        "--height",
        "48",
        "--out",
        out,
    )
    assert video.returncode == 0 and os.path.getsize(out) > 0, video.stderr


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_registered_agent_trains_resumes_and_renders_with_its_own_field(project_with_toy, tmp_path):
    project, workdir = project_with_toy, str(tmp_path / "toy-run")
    common = ["launch/run.py", "--config=configs/smoke.py", "--config.agent.name=toy", f"--config.workdir={workdir}"]
    common += ["--config.env=dmc:slider-reach"]  # The task added from outside.
    done = _run(project, *common, "--config.agent.exploration_noise=0.3", "--config.num_steps=300")
    assert done.returncode == 0, done.stderr
    with open(os.path.join(workdir, "config.json")) as f:
        saved = json.load(f)
    assert saved["agent"]["name"] == "toy" and saved["agent"]["exploration_noise"] == 0.3
    assert saved["env"] == "dmc:slider-reach"
    assert "num_action_samples" not in saved["agent"]  # SSPG's fields are not the toy's.
    with open(os.path.join(workdir, "metrics", "train.csv")) as f:
        assert "toy_metric" in f.readline()  # Its own metric reaches the CSV with no list to edit.

    resumed = _run(project, *common, "--config.agent.exploration_noise=0.3", "--config.num_steps=400")
    assert resumed.returncode == 0, resumed.stderr
    assert "Resumed" in resumed.stdout and "Done: 400 steps" in resumed.stdout

    refused = _run(project, *common, "--config.agent.exploration_noise=-1")
    assert refused.returncode == 2 and "exploration_noise" in refused.stderr.splitlines()[-1]

    _assert_renders(project, workdir, str(tmp_path / "toy.mp4"))


LINES_LOGGER = '''
import os

from launch.loggers.base import STREAMS, Logger


class Lines(Logger):
    """`<stream>.lines` in the seed's metrics folder: `step=<step> return=<...>` per row."""

    def __init__(self, context):
        folder = os.path.join(context.workdir, "metrics")
        self._files = {s: open(os.path.join(folder, f"{s}.lines"), "a") for s in STREAMS}

    def write(self, stream, row):
        self._files[stream].write(f"step={row['step']}\\n")
        self._files[stream].flush()

    def close(self):
        for f in self._files.values():
            f.close()
'''


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_logger_added_from_outside_sees_every_step_once_across_a_kill(project_with_toy, tmp_path):
    from tests.fakes import kill_at_checkpoint

    project = project_with_toy
    # A package of the user's own, named by its import path: nothing under launch/ changes.
    (project / "my_loggers").mkdir()
    (project / "my_loggers" / "__init__.py").write_text("")
    (project / "my_loggers" / "lines.py").write_text(LINES_LOGGER)
    workdir = str(tmp_path / "lines-run")
    flags = ["agent.name=toy", "env=dmc:slider-reach", "num_steps=600", "checkpoint_every=200", "eval_every=100"]
    flags += ["progress=False"]
    flags += [f"workdir={workdir}", "loggers=('csv', 'my_loggers.lines:Lines')"]
    cmd = [sys.executable, "launch/run.py", "--config=configs/smoke.py", *(f"--config.{f}" for f in flags)]
    cwd = os.getcwd()
    os.chdir(project)
    try:
        kill_at_checkpoint(cmd, workdir, 200)
    finally:
        os.chdir(cwd)
    done = _run(project, *cmd[1:])
    assert done.returncode == 0, done.stderr
    for stream, every in (("train", 50), ("eval", 100)):
        with open(os.path.join(workdir, "metrics", f"{stream}.lines")) as f:
            steps = [int(line.split("=")[1]) for line in f]
        assert steps == list(range(every, 601, every)), stream  # Each step once, though the run was killed.


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_a_critic_ensemble_added_from_outside_trains_all_its_critics_resumes_and_renders(project_with_toy, tmp_path):
    """REDQ: 5 critics, a target over a random pair, the actor on their mean; nothing in the base changes."""
    project, workdir = project_with_toy, str(tmp_path / "redq-run")
    common = ["launch/run.py", "--config=configs/smoke.py", "--config.agent.name=redq", f"--config.workdir={workdir}"]
    done = _run(project, *common, "--config.num_steps=300", "--config.checkpoint_every=150")
    assert done.returncode == 0, done.stderr
    first = _checkpoint_tensors(workdir, 150)
    last = _checkpoint_tensors(workdir, 300)
    for network in ("critic", "target_critic"):
        weights = [k for k in last if k.startswith(f"learner.{network}.") and "weights" in k]
        assert weights and all(last[k].shape[0] == 5 for k in weights), weights  # J = 5 members, one seed.
        for k in weights:  # Every member moved: each is trained (and its target follows), none is left out.
            moved = (last[k] - first[k]).flatten(1).abs().amax(1)
            assert bool((moved > 0).all()), (k, moved)
    with open(os.path.join(workdir, "config.json")) as f:
        saved = json.load(f)["agent"]
    assert saved["num_critics"] == 5 and saved["target_subset"] == 2
    with open(os.path.join(workdir, "metrics", "train.csv")) as f:
        assert "q_spread" in f.readline()

    resumed = _run(project, *common, "--config.num_steps=400", "--config.checkpoint_every=150")
    assert resumed.returncode == 0 and "Resumed" in resumed.stdout, resumed.stderr
    refused = _run(project, *common, "--config.agent.target_subset=6")
    assert refused.returncode == 2 and "target_subset" in refused.stderr.splitlines()[-1]
    _assert_renders(project, workdir, str(tmp_path / "redq.mp4"))


def _checkpoint_tensors(workdir: str, step: int) -> dict:
    import torch

    state = torch.load(os.path.join(workdir, "checkpoints", f"ckpt-{step}.pt"), weights_only=True)

    def walk(value, prefix=""):
        if isinstance(value, torch.Tensor):
            yield prefix.rstrip("."), value
        elif isinstance(value, dict):
            for key, item in value.items():
                yield from walk(item, f"{prefix}{key}.")

    return dict(walk(state["agent"]))


@pytest.mark.slow  # Starts a local Ray.
@pytest.mark.xdist_group("ray")
def test_a_sweep_runs_an_agent_and_a_logger_added_from_outside(project_with_toy, tmp_path):
    """The REDQ agent of the copy, and a logger in a package outside the project found by PYTHONPATH, in a sweep."""
    project = project_with_toy
    plugins = tmp_path / "plugins"
    (plugins / "my_loggers").mkdir(parents=True)
    (plugins / "my_loggers" / "__init__.py").write_text("")
    (plugins / "my_loggers" / "lines.py").write_text(LINES_LOGGER)
    sweep_file = tmp_path / "sweep.py"
    sweep_file.write_text(
        "from ml_collections import config_dict\n\n\ndef get_config():\n    return config_dict.ConfigDict({"
        "'base': 'configs/smoke.py', 'envs': ['dmc:cartpole-swingup'], 'agents': ['redq'], 'seeds': [0], "
        "'overrides': {'num_steps': 200, 'eval_every': 100, 'checkpoint_every': 100, "
        "'loggers': ('csv', 'my_loggers.lines:Lines')}})\n"
    )
    env = {**os.environ, "PYTHONPATH": str(plugins)}
    done = subprocess.run(
        [sys.executable, "launch/sweep.py", f"--sweep={sweep_file}", f"--dir={tmp_path / 'out'}"],
        cwd=project,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    metrics = tmp_path / "out" / "dmc_cartpole-swingup" / "redq" / "seed0" / "metrics"
    assert (metrics / "eval.lines").read_text().split() == ["step=100", "step=200"]
    assert "q_spread" in (metrics / "train.csv").read_text().splitlines()[0]


def test_a_run_saved_before_an_agent_field_existed_resumes_at_its_default(tmp_path):
    """`num_critics` arrived after runs were saved without it: they trained with two critics, and resume."""
    import torch

    from launch.training import checkpoints
    from launch.training.train import train
    from tests.fakes import save_edited_checkpoint, smoke_config

    train(smoke_config(tmp_path, num_steps=200, checkpoint_every=200, eval_every=200))
    run = tmp_path / "run"
    saved = json.loads((run / "config.json").read_text())
    del saved["agent"]["num_critics"]
    (run / "config.json").write_text(json.dumps(saved))
    (path,) = checkpoints.list_checkpoints(str(run / "checkpoints"))
    state = torch.load(path, weights_only=True)
    config = json.loads(state["config"])
    del config["agent"]["num_critics"]
    state["config"] = json.dumps(config)
    save_edited_checkpoint(state, path)
    assert train(smoke_config(tmp_path, num_steps=400, checkpoint_every=200, eval_every=200))["steps"] == 400
    with pytest.raises(Exception, match="num_critics: 2 there, 3 now"):  # A real change is still another run.
        train(smoke_config(tmp_path, num_steps=600, checkpoint_every=200, eval_every=200, **{"agent.num_critics": 3}))
