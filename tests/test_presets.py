"""The presets, field by field: `:official` against the authors' code, `:paper` against the paper.

The expected values are written down by hand from the authors' repository
(ResearchSharedCode/Generalized-Maximum-Entropy-RL at e0dc8af: main.py's argparse
defaults and training loop, sspg.py's update, model.py's policy) and from the paper,
not read from `configs/base.py`.
"""

import importlib

import pytest

from launch.resolve import resolve_config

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
}
DEFAULT_SSPG = {"agent.entropy_estimator": "sample", "agent.actor_gradient": "reparameterized", "agent.alpha": 0.2}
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


@pytest.mark.parametrize("task,variant,expected", CASES)
def test_each_preset_resolves_to_its_source(tmp_path, task, variant, expected):
    cfg = _resolved(task, variant, tmp_path)
    for field, value in expected.items():
        if field == "agent.alpha" and task in HUMANOIDS:
            value = 0.1  # The authors' Humanoid setting.
        assert _get(cfg, field) == value, f"{task}:{variant} {field}"
    assert cfg["variant"] == ("" if variant == "sspg" else variant)


@pytest.mark.parametrize("task", TASKS)
def test_sac_keeps_its_own_learned_alpha_on_every_task(tmp_path, task):
    agent = _resolved(task, "sac", tmp_path)["agent"]
    assert agent["name"] == "sac" and agent["alpha"] == 1.0 and agent["tune_alpha"] is True
    assert "entropy_estimator" not in agent
