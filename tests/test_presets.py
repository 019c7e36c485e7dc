"""The presets, field by field: `:official` against the authors' code, `:paper` against the paper,
`:td3-fujimoto` against TD3's authors' code.

The expected values are written down by hand from the authors' repository
(ResearchSharedCode/Generalized-Maximum-Entropy-RL at e0dc8af: main.py's argparse
defaults and training loop, sspg.py's update, model.py's policy), from the paper,
and from sfujim/TD3, not read from `configs/base.py` or the agents' configs.
"""

import importlib
import os
import subprocess
import sys

import pytest
import torch

from launch.loggers import read_rows
from launch.training.resolve import resolve_config
from tests.fakes import kill_at_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

AUTHORS_CODE = {
    "start_steps": 10_000,  # main.py --start_steps
    "agent.name": "sspg",
    "agent.entropy_estimator": "gaussian",  # model.py normal_entropy of the pre-tanh Gaussian
    "agent.actor_gradient": "authors_code",  # sspg.py: -alpha * entropy_batch - log_pi * min_qf_pi.data
    "agent.entropy_in_critic_target": True,  # sspg.py: reward + alpha * next_entropy + mask * gamma * min_q
    "agent.mask_entropy_at_termination": False,
    "agent.num_action_samples": 1,
    "agent.log_std_bound": "clamp",  # model.py: torch.clamp(log_std, -20, 2)
    "agent.hidden": [256, 256],  # --hidden_size 256, two hidden layers
    "agent.actor_lr": 3e-4,  # --lr, for the policy and the critic alike
    "agent.critic_lr": 3e-4,
    "agent.batch_size": 256,
    "agent.gamma": 0.99,
    "agent.tau": 0.005,
    "agent.alpha": 0.2,
    "agent.tune_alpha": False,  # --automatic_entropy_tuning False
    "agent.replay_size": 1_000_000,
    "agent.min_replay": 257,  # updates while len(memory) > batch_size
    "agent.updates_per_step": 1.0,
    "agent.n_step": 1,
}
PAPER = {
    "agent.name": "sspg",
    "agent.entropy_estimator": "gaussian",  # section 6.1: 1/2 ln det(2 pi e Sigma)
    "agent.actor_gradient": "reparameterized",  # eq. 14
    "agent.entropy_in_critic_target": True,  # eq. 15
    "agent.mask_entropy_at_termination": False,  # eq. 7
    "agent.num_action_samples": 1,
    "agent.alpha": 0.2,  # the authors' fixed temperature: the paper gives none of its own
    "agent.tune_alpha": False,
}
# Ours: alpha learned from SAC's initial value toward -|A|, on every task (Humanoid included).
DEFAULT_SSPG = {
    "agent.entropy_estimator": "sample",
    "agent.actor_gradient": "reparameterized",
    "agent.alpha": 1.0,
    "agent.tune_alpha": True,
    "agent.target_entropy": None,
}
# sfujim/TD3 at 10a61fa: main.py's argparse defaults (--expl_noise, --policy_noise, --noise_clip, --policy_freq,
# --batch_size, --discount, --tau, in units of half the action range, which is 1 here) and TD3.py's Adam lr.
TD3_FUJIMOTO = {
    "agent.name": "td3",
    "agent.exploration_noise": 0.1,
    "agent.policy_noise": 0.2,
    "agent.noise_clip": 0.5,
    "agent.policy_delay": 2,
    "agent.batch_size": 256,
    "agent.gamma": 0.99,
    "agent.tau": 0.005,
    "agent.actor_lr": 3e-4,
    "agent.critic_lr": 3e-4,
    "agent.hidden": [256, 256],
}
TASKS = ["walker", "cheetah", "humanoid", "hopper", "walker2d", "halfcheetah", "ant", "humanoid_gym"]
HUMANOIDS = ("humanoid", "humanoid_gym")


def _resolved(task, variant, tmp_path):
    config = importlib.import_module(f"configs.{task}").get_config(variant)
    config.workdir = str(tmp_path / "run")
    return resolve_config(config)


def _get(cfg, dotted):
    for part in dotted.split("."):
        cfg = cfg[part]
    return cfg


CASES = [(task, "official", AUTHORS_CODE) for task in TASKS] + [(task, "paper", PAPER) for task in TASKS]
CASES += [(task, "sspg", DEFAULT_SSPG) for task in TASKS]
CASES += [(task, "td3-fujimoto", TD3_FUJIMOTO) for task in TASKS]  # An agent's own preset (its PRESETS).


@pytest.mark.parametrize("task,variant,expected", CASES)
def test_each_preset_resolves_to_its_source(tmp_path, task, variant, expected):
    cfg = _resolved(task, variant, tmp_path)
    for field, value in expected.items():
        if field == "agent.alpha" and task in HUMANOIDS and variant != "sspg":
            value = 0.1  # The authors' Humanoid setting.
        assert _get(cfg, field) == value, f"{task}:{variant} {field}"
    assert cfg["variant"] == ("" if variant == "sspg" else variant)


def test_td3_defaults_depart_from_fujimotos_in_exploration_noise_alone(tmp_path):
    default, published = (_resolved("walker", v, tmp_path)["agent"] for v in ("td3", "td3-fujimoto"))
    assert {k for k in default if default[k] != published[k]} == {"exploration_noise"}
    assert default["exploration_noise"] == 0.2


@pytest.mark.parametrize("task", TASKS)
def test_sac_keeps_its_own_learned_alpha_on_every_task(tmp_path, task):
    agent = _resolved(task, "sac", tmp_path)["agent"]
    assert agent["name"] == "sac" and agent["alpha"] == 1.0 and agent["tune_alpha"] is True
    assert "entropy_estimator" not in agent


def _eval_and_weights(workdir):
    _, rows = read_rows(os.path.join(workdir, "metrics", "eval.csv"))
    saved = torch.load(os.path.join(workdir, "checkpoints", "latest"), weights_only=True)["agent"]["learner"]
    return [(r["step"], r["eval_return_mean"]) for r in rows], saved


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize("variant", ["official", "paper"])
def test_the_presets_train_and_resume_exactly_from_the_command_line(tmp_path, variant):
    """`--config=configs/hopper.py:<preset>` SIGKILLed after a checkpoint and rerun ends as a run never stopped."""
    settings = ["num_steps=500", "checkpoint_every=300", "eval_every=250", "eval_episodes=1", "progress=False"]
    if variant == "paper":  # The compiled update's resume from the command line is `official`'s to show: `paper`'s
        settings.append("compile=False")  # own settings resume eagerly, without a compile in each of its three runs.

    def command(workdir):
        flags = [f"--config.{s}" for s in [*settings, f"workdir={workdir}"]]
        return [sys.executable, os.path.join(ROOT, "launch", "run.py"), f"--config=configs/hopper.py:{variant}", *flags]

    straight, resumed = str(tmp_path / "straight"), str(tmp_path / "resumed")
    assert subprocess.run(command(straight), cwd=ROOT, capture_output=True, timeout=600).returncode == 0
    kill_at_checkpoint(command(resumed), resumed, 300)
    done = subprocess.run(command(resumed), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    (rows_a, saved_a), (rows_b, saved_b) = _eval_and_weights(straight), _eval_and_weights(resumed)
    assert rows_a == rows_b and [s for s, _ in rows_a] == ["250", "500"]
    for net in ("policy", "critic", "target_critic"):
        for key, value in saved_a[net].items():
            assert torch.equal(value, saved_b[net][key]), f"{variant}: {net}.{key} differs after resume"
