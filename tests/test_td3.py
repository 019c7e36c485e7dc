"""TD3 against Fujimoto et al. (2018), Algorithm 1: the clipped double-Q target, target policy smoothing,
delayed policy and target updates, the actor through Q1, and a config without a temperature."""

import pytest
import torch

from agents import registry
from agents.config import AgentConfigError
from agents.replay import Batch, ReplayBuffer
from agents.td3 import losses
from agents.td3.config import TD3Config
from agents.td3.learner import TD3Learner

OBS, ACT, B = 4, 2, 8
REWARD = torch.tensor([1.0, -0.5, 2.0])
DISCOUNT = torch.tensor([1.0, 0.0, 1.0])  # The second transition is terminal: it never bootstraps.
NEXT_Q = torch.tensor([[3.0, -1.0, 0.5], [2.0, 4.0, 0.25]])  # [J, B]


def test_the_target_is_the_reward_plus_the_discounted_minimum_of_the_target_critics():
    y = losses.critic_target(REWARD, DISCOUNT, NEXT_Q, gamma=0.9)
    by_hand = [1.0 + 0.9 * 1.0 * min(3.0, 2.0), -0.5 + 0.0, 2.0 + 0.9 * 1.0 * min(0.5, 0.25)]
    torch.testing.assert_close(y, torch.tensor(by_hand))
    assert not y.requires_grad


@pytest.mark.parametrize(
    "action,eps,expected",
    [
        (0.0, 1.0, 0.2),  # sigma eps = 0.2, inside the clip.
        (0.0, 5.0, 0.5),  # sigma eps = 1.0, clipped to c = 0.5.
        (0.0, -5.0, -0.5),
        (0.9, 1.0, 1.0),  # 0.9 + 0.2, clamped to the action bound.
        (-0.9, -5.0, -1.0),
    ],
)
def test_target_policy_smoothing_clips_the_noise_then_the_action(action, eps, expected):
    out = losses.smoothed_target_action(torch.tensor([action]), torch.tensor([eps]), policy_noise=0.2, noise_clip=0.5)
    assert out.item() == pytest.approx(expected)


def _learner(**kwargs):
    torch.manual_seed(0)
    config = TD3Config(hidden=(16, 16), batch_size=B, **kwargs)
    return TD3Learner(OBS, ACT, ReplayBuffer(64, OBS, ACT), config)


def _batch(seed=1):
    g = torch.Generator().manual_seed(seed)
    parts = (
        torch.randn(B, OBS, generator=g),
        torch.rand(B, ACT, generator=g) * 2 - 1,
        torch.randn(B, generator=g),
        (torch.rand(B, generator=g) > 0.3).float(),
        torch.randn(B, OBS, generator=g),
    )
    return Batch(*(t[None] for t in parts))


def _copy(module):
    return [p.detach().clone() for p in module.parameters()]


def _moved(before, module):
    return any(not torch.equal(a, b) for a, b in zip(before, module.parameters()))


def test_the_actor_and_every_target_move_only_every_policy_delay_updates():
    learner = _learner(policy_delay=3)
    for update in range(6):
        nets = {n: _copy(getattr(learner, n)) for n in ("critic", "policy", "target_critic", "target_policy")}
        learner.schedule()  # As `step` does, around each update.
        learner.update(_batch(update))
        learner.num_updates += 1
        assert _moved(nets["critic"], learner.critic)  # The critics learn at every update.
        delayed = update % 3 == 0
        for name in ("policy", "target_critic", "target_policy"):
            assert _moved(nets[name], getattr(learner, name)) == delayed, (update, name)


def test_targets_move_by_exactly_tau_toward_their_networks():
    learner = _learner(tau=0.1, policy_delay=1)
    before = {n: _copy(getattr(learner, n)) for n in ("target_critic", "target_policy")}
    learner.update(_batch())
    for target, online in (("target_critic", "critic"), ("target_policy", "policy")):
        for old, new, net in zip(
            before[target], getattr(learner, target).parameters(), getattr(learner, online).parameters()
        ):
            torch.testing.assert_close(new, old + 0.1 * (net.detach() - old))


def test_the_actor_follows_the_first_critic_not_the_minimum():
    learner = _learner(policy_delay=1)
    with torch.no_grad():  # Make Q2 the smaller: an actor of min_j Q_j would follow it instead.
        learner.critic.net.biases[-1][1::2] -= 100.0
    batch = _batch()
    policy = TD3Learner.make_policy(OBS, ACT, learner.config)
    policy.load_state_dict(learner.policy.state_dict())
    learner.critic_optimizer.param_groups[0]["lr"] = 0.0  # The critic step leaves Q as it is.
    critic = [p.detach().clone() for p in learner.critic.parameters()]
    learner.update(batch)
    for p, c in zip(learner.critic.parameters(), critic):
        p.data.copy_(c)
    q1 = learner.critic(batch.obs, policy(batch.obs))[:, 0]
    expected = torch.autograd.grad(-q1.mean(), list(policy.parameters()))
    for p, e in zip(learner.policy.parameters(), expected):
        torch.testing.assert_close(p.grad, e, rtol=1e-5, atol=1e-7)


def test_exploration_noise_comes_from_each_seeds_own_generator_and_evaluation_has_none():
    learner = _learner(exploration_noise=0.3)
    obs = torch.randn(1, OBS)
    state = learner.noise[0].get_state()
    noisy = learner.policy.act(obs, deterministic=False)
    learner.noise[0].set_state(state)
    assert torch.equal(noisy, learner.policy.act(obs, deterministic=False))  # Drawn from noise[0] alone.
    mean = learner.policy.act(obs, deterministic=True)
    assert torch.equal(mean, learner.policy(obs.unsqueeze(1))[:, 0]) and not torch.equal(mean, noisy)


def test_td3_has_no_temperature_and_its_own_fields_are_checked():
    fields = registry.config_class("td3").field_types()
    assert not {"alpha", "alpha_lr", "tune_alpha", "target_entropy", "log_std_bound"} & set(fields)
    with pytest.raises(AgentConfigError, match="agent.alpha is a field of sspg, sac; agent.name='td3'"):
        registry.resolve({"name": "td3", "alpha": 0.2})
    with pytest.raises(AgentConfigError, match="agent.policy_delay must be >= 1"):
        TD3Config(policy_delay=0)
    with pytest.raises(AgentConfigError, match="agent.noise_clip must be a finite number >= 0"):
        TD3Config(noise_clip=float("nan"))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
def test_td3_trains_from_the_command_line_into_a_folder_that_names_it_and_records_videos(tmp_path, monkeypatch):
    import os

    from launch.training.train import train
    from tests.fakes import smoke_config

    monkeypatch.chdir(tmp_path)
    config = smoke_config(tmp_path, num_steps=200, eval_every=100, video_every=200, **{"agent.name": "td3"})
    config.workdir = ""
    summary = train(config)
    assert os.path.basename(summary["workdir"]).startswith("smoke-td3-dmc_cartpole-swingup-seed0-")
    assert os.path.getsize(os.path.join(summary["workdir"], "videos", "step-200.mp4")) > 0
