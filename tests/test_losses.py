"""SSPG's and SAC's losses against the paper's equations, computed by hand.

Each test would fail if a sign, a discount, a mask or a detach were wrong.
"""

import copy
import math

import numpy as np
import pytest
import torch

from agents.networks import EnsembleCritic, TanhGaussianPolicy, gaussian_entropy
from agents.replay import Batch, ReplayBuffer
from agents.sac.config import SACConfig
from agents.sac.learner import SACLearner
from agents.sac.losses import critic_target as sac_critic_target
from agents.sspg import losses
from agents.sspg.config import SSPGConfig
from agents.sspg.learner import SSPGLearner

GAMMA, ALPHA = 0.99, 0.2


def test_closed_form_entropy_equals_torch_normal_entropy():
    log_std = torch.randn(5, 3)
    expected = torch.distributions.Normal(torch.zeros(5, 3), log_std.exp()).entropy().sum(-1)
    torch.testing.assert_close(gaussian_entropy(log_std), expected)
    # 0.5 * sum log(2 pi e sigma^2), the paper's section 6.1 form.
    by_hand = 0.5 * torch.log(2 * math.pi * math.e * (2 * log_std).exp()).sum(-1)
    torch.testing.assert_close(gaussian_entropy(log_std), by_hand)


def test_entropy_gradient_reaches_only_the_log_std_head():
    torch.manual_seed(0)
    policy = TanhGaussianPolicy(4, 3, (8, 8))
    gaussian_entropy(policy(torch.randn(1, 6, 4)).log_std).sum().backward()
    last = policy.net.weights[-1]  # [K, hidden, 2A]: mean columns, then log-std columns.
    assert last.grad[..., 3:].abs().sum() > 0  # log-std outputs.
    assert last.grad[..., :3].abs().sum() == 0  # mean outputs.


def test_squashed_log_prob_matches_torch_tanh_transform():
    torch.manual_seed(0)
    policy = TanhGaussianPolicy(4, 2, (8, 8))
    obs = torch.randn(1, 7, 4)
    torch.manual_seed(1)
    out = policy(obs, num_samples=3)
    mu, log_std = policy.distribution(obs)
    dist = torch.distributions.TransformedDistribution(
        torch.distributions.Normal(mu, log_std.exp()), [torch.distributions.TanhTransform()]
    )
    expected = dist.log_prob(out.action.clamp(-1 + 1e-6, 1 - 1e-6)).sum(-1)
    torch.testing.assert_close(out.log_prob, expected, rtol=1e-3, atol=1e-3)
    assert out.action.shape == (1, 3, 7, 2) and out.log_prob.shape == (1, 3, 7)


def test_twin_critic_is_two_independent_mlps():
    torch.manual_seed(0)
    critic = EnsembleCritic(3, 2, (5, 4))
    obs, act = torch.randn(1, 6, 3), torch.randn(1, 6, 2)
    q = critic(obs, act)
    weights, biases = critic.net.weights, critic.net.biases
    for j in range(2):
        x = torch.cat([obs[0], act[0]], -1)
        for i, (w, b) in enumerate(zip(weights, biases)):
            x = x @ w[j] + b[j, 0]
            if i < len(weights) - 1:
                x = torch.relu(x)
        torch.testing.assert_close(q[0, j], x[:, 0])
    assert critic(obs.expand(1, 4, 6, 3), act.expand(1, 4, 6, 2)).shape == (1, 2, 4, 6)


def test_twin_critic_follows_its_parameters_through_copies_and_conversions():
    torch.manual_seed(0)
    critic = EnsembleCritic(3, 2, (5, 4))
    obs, act = torch.randn(1, 6, 3), torch.randn(1, 6, 2)
    twin = copy.deepcopy(critic)
    with torch.no_grad():
        twin.net.biases[-1].add_(1.0)
    torch.testing.assert_close(twin(obs, act), critic(obs, act) + 1.0)
    torch.__future__.set_overwrite_module_params_on_conversion(True)
    try:
        critic.double()  # Makes new Parameter objects.
    finally:
        torch.__future__.set_overwrite_module_params_on_conversion(False)
    assert critic(obs.double(), act.double()).dtype == torch.float64


# Two transitions: index 0 is terminal (d = 0), index 1 a time-limit end (d = 1).
REWARD = torch.tensor([1.0, 2.0])
DISCOUNT = torch.tensor([0.0, 1.0])
NEXT_ENTROPY = torch.tensor([0.5, -1.5])
# next_q[j, i, b]: critic j, sample i, transition b.
NEXT_Q_N1 = torch.tensor([[[10.0, 20.0]], [[12.0, 18.0]]])
NEXT_Q_N3 = torch.tensor([[[10.0, 20.0], [4.0, 6.0], [7.0, 1.0]], [[12.0, 18.0], [3.0, 8.0], [9.0, 2.0]]])


def _by_hand(next_q, entropy_term=True, mask=(1.0, 1.0), alpha=ALPHA):
    """`y = r + alpha H(s') + gamma d mean_i min_j Q_j(s', a_i)`, one transition at a time."""
    ys = []
    for b in range(2):
        samples = next_q.shape[1]
        v = sum(min(next_q[0, i, b].item(), next_q[1, i, b].item()) for i in range(samples)) / samples
        y = REWARD[b].item() + GAMMA * DISCOUNT[b].item() * v
        if entropy_term:
            y += alpha * mask[b] * NEXT_ENTROPY[b].item()
        ys.append(y)
    return torch.tensor(ys)


@pytest.mark.parametrize("next_q", [NEXT_Q_N1, NEXT_Q_N3], ids=["N=1", "N=3"])
def test_sspg_critic_target_is_eq_15(next_q):
    y = losses.critic_target(REWARD, DISCOUNT, next_q, NEXT_ENTROPY, alpha=ALPHA, gamma=GAMMA)
    torch.testing.assert_close(y, _by_hand(next_q))
    # The terminal transition does not bootstrap; the time-limit one does.
    assert y[0].item() == pytest.approx(1.0 + ALPHA * 0.5)


def test_sspg_critic_target_with_alpha_zero_is_plain_td():
    y = losses.critic_target(REWARD, DISCOUNT, NEXT_Q_N3, NEXT_ENTROPY, alpha=0.0, gamma=GAMMA)
    td = REWARD + GAMMA * DISCOUNT * NEXT_Q_N3.min(0).values.mean(0)
    torch.testing.assert_close(y, td)


def test_sspg_critic_target_eq_16_leaves_entropy_out():
    y = losses.critic_target(
        REWARD, DISCOUNT, NEXT_Q_N3, NEXT_ENTROPY, alpha=ALPHA, gamma=GAMMA, entropy_in_critic_target=False
    )
    torch.testing.assert_close(y, _by_hand(NEXT_Q_N3, entropy_term=False))


def test_sspg_entropy_mask_drops_the_terminal_entropy_only():
    mask = (DISCOUNT > 0).float()
    y = losses.critic_target(REWARD, DISCOUNT, NEXT_Q_N1, NEXT_ENTROPY, alpha=ALPHA, gamma=GAMMA, entropy_mask=mask)
    torch.testing.assert_close(y, _by_hand(NEXT_Q_N1, mask=(0.0, 1.0)))


def test_critic_targets_carry_no_gradient():
    q = NEXT_Q_N3.clone().requires_grad_(True)
    h = NEXT_ENTROPY.clone().requires_grad_(True)
    assert not losses.critic_target(REWARD, DISCOUNT, q, h, alpha=ALPHA, gamma=GAMMA).requires_grad
    assert not sac_critic_target(REWARD, DISCOUNT, q, h.expand(3, 2), alpha=ALPHA, gamma=GAMMA).requires_grad


def test_sac_critic_target_by_hand():
    next_log_prob = torch.tensor([[0.3, -0.7]])
    y = sac_critic_target(REWARD, DISCOUNT, NEXT_Q_N1, next_log_prob, alpha=ALPHA, gamma=GAMMA)
    expected = torch.tensor([1.0, 2.0 + GAMMA * (18.0 - ALPHA * -0.7)])
    torch.testing.assert_close(y, expected)


def _policy_grads(policy, loss):
    return torch.autograd.grad(loss, list(policy.parameters()), retain_graph=True, allow_unused=True)


def test_actor_gradient_contains_exactly_alpha_grad_next_entropy():
    torch.manual_seed(0)
    policy, critic = TanhGaussianPolicy(4, 2, (16, 16)), EnsembleCritic(4, 2, (16, 16))
    obs, next_obs = torch.randn(1, 8, 4), torch.randn(1, 8, 4)
    pi = policy(torch.cat([obs, next_obs], 1), num_samples=3)
    here, there = pi.split(8)
    q = critic(obs.unsqueeze(1).expand(-1, 3, -1, -1), here.action).min(1).values
    next_entropy = gaussian_entropy(there.log_std)
    for gradient in SSPGConfig.ACTOR_GRADIENTS:
        q_term = losses.actor_q_term(q, here, gradient)
        with_h = _policy_grads(policy, losses.actor_loss(q_term, next_entropy, alpha=ALPHA).sum())
        without = _policy_grads(policy, losses.actor_loss(q_term, next_entropy, alpha=0.0).sum())
        grad_h = _policy_grads(policy, next_entropy.mean())
        for a, b, h in zip(with_h, without, grad_h):
            # Minimising -(... + alpha H): the loss gradient moves by -alpha * grad H(s').
            torch.testing.assert_close(a - b, -ALPHA * h, rtol=1e-5, atol=1e-6)
        assert any(h.abs().sum() > 0 for h in grad_h)


CONFIGS = {SSPGLearner: SSPGConfig, SACLearner: SACConfig}


def _learner(cls, frozen_critic=False, **kwargs):
    """A small learner; `frozen_critic` makes its critic step a no-op (learning rate 0)."""
    torch.manual_seed(0)
    replay = ReplayBuffer(64, 4, 2)
    learner = cls(4, 2, replay, CONFIGS[cls](hidden=(16, 16), batch_size=8, **kwargs))
    if frozen_critic:
        learner.critic_optimizer.param_groups[0]["lr"] = 0.0
    return learner


def _batch(terminal_all=False):
    g = torch.Generator().manual_seed(1)
    discount = torch.zeros(8) if terminal_all else torch.tensor([0.0, 1, 1, 1, 0, 1, 1, 1])
    parts = (
        torch.randn(8, 4, generator=g),
        torch.rand(8, 2, generator=g) * 2 - 1,
        torch.randn(8, generator=g),
        discount,
        torch.randn(8, 4, generator=g),
    )
    return Batch(*(t[None] for t in parts))  # One seed: [K=1, B, ...].


def test_sspg_actor_uses_the_entropy_of_the_next_state():
    # With a zero last critic layer and no critic learning, Q has no gradient: the policy's
    # whole gradient is -alpha * grad mean H(.|s'), at the *next* states of the batch.
    learner = _learner(SSPGLearner, frozen_critic=True, entropy_estimator="gaussian", alpha=ALPHA)
    with torch.no_grad():
        learner.critic.net.weights[-1].zero_()
    batch = _batch()
    reference = TanhGaussianPolicy(4, 2, (16, 16))
    reference.load_state_dict(learner.policy.state_dict())
    learner.update(batch)
    _, log_std = reference.distribution(batch.next_obs)
    expected = torch.autograd.grad(-ALPHA * gaussian_entropy(log_std).mean(), list(reference.parameters()))
    for p, e in zip(learner.policy.parameters(), expected):
        torch.testing.assert_close(p.grad, e, rtol=1e-5, atol=1e-7)


def test_sspg_sample_entropy_is_that_of_the_squashed_policy_at_the_next_state():
    # As above, with the default estimator: the policy's whole gradient is that of
    # -alpha * mean_B[-(1/N) sum_i log pi(a_i|s')], with the same noise as the update.
    learner = _learner(SSPGLearner, frozen_critic=True, num_action_samples=3, alpha=ALPHA)
    assert learner.config.entropy_estimator == "sample"
    with torch.no_grad():
        learner.critic.net.weights[-1].zero_()
    batch = _batch()
    reference = TanhGaussianPolicy(4, 2, (16, 16))
    reference.load_state_dict(learner.policy.state_dict())
    reference.noise = [torch.Generator().set_state(learner.policy.noise[0].get_state())]  # The update's noise.
    learner.update(batch)
    out = reference(torch.cat([batch.obs, batch.next_obs], 1), num_samples=3)
    next_entropy = -out.log_prob[..., 8:].mean(-2)
    expected = torch.autograd.grad(-ALPHA * next_entropy.mean(), list(reference.parameters()))
    for p, e in zip(learner.policy.parameters(), expected):
        torch.testing.assert_close(p.grad, e, rtol=1e-5, atol=1e-7)
    # It reaches the mean head too (through a = tanh(mu + sigma eps)), unlike the closed form.
    assert learner.policy.net.weights[-1].grad[..., :2].abs().sum() > 0


def test_sspg_learns_alpha_by_default_on_the_entropy_of_the_next_state():
    # J(alpha) = log alpha * mean_B[H(.|s') - target]: its gradient in log alpha is that mean, with the
    # entropy the reward is shaped with (here the closed form, to compute it by hand), not the state's.
    learner = _learner(SSPGLearner, entropy_estimator="gaussian", target_entropy=-1.5)
    assert learner.tune_alpha and learner.alpha.item() == 1.0  # The default: learned, from SAC's 1.0.
    batch = _batch()
    reference = TanhGaussianPolicy(4, 2, (16, 16))
    reference.load_state_dict(learner.policy.state_dict())
    with torch.no_grad():
        next_entropy = gaussian_entropy(reference.distribution(batch.next_obs)[1])
        here_entropy = gaussian_entropy(reference.distribution(batch.obs)[1])
    metrics = learner.update(batch)
    expected = (next_entropy - (-1.5)).mean().reshape(1)
    torch.testing.assert_close(learner.log_alpha.grad, expected)
    assert not torch.allclose(learner.log_alpha.grad, (here_entropy + 1.5).mean().reshape(1))
    assert metrics["alpha"].item() == 1.0  # The update used the alpha it started with ...
    assert learner.alpha.item() < 1.0  # ... and the entropy above its target lowered it.


def test_sspg_entropy_mask_reaches_the_actor():
    learner = _learner(SSPGLearner, frozen_critic=True, mask_entropy_at_termination=True)
    with torch.no_grad():
        learner.critic.net.weights[-1].zero_()
    learner.update(_batch(terminal_all=True))
    # Every s' terminal and masked, Q flat: nothing to learn from.
    assert all(p.grad.abs().sum() == 0 for p in learner.policy.parameters())


@pytest.mark.parametrize("cls", [SSPGLearner, SACLearner])
def test_target_networks_move_by_exactly_tau(cls):
    learner = _learner(cls, tau=0.1)
    before = [p.detach().clone() for p in learner.target_critic.parameters()]
    learner.update(_batch())
    for old, new, online in zip(before, learner.target_critic.parameters(), learner.critic.parameters()):
        torch.testing.assert_close(new, old + 0.1 * (online.detach() - old))
        assert new.grad is None


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"num_action_samples": 4},
        {"actor_gradient": "likelihood_ratio", "num_action_samples": 2},
        {"actor_gradient": "authors_code"},
        {"entropy_estimator": "gaussian", "log_std_bound": "tanh"},
        {"entropy_estimator": "gaussian", "num_action_samples": 3},
        {"entropy_in_critic_target": False},
        {"tune_alpha": True},
    ],
)
def test_sspg_variants_update_with_finite_losses(kwargs):
    learner = _learner(SSPGLearner, **kwargs)
    metrics = learner.update(_batch())
    assert all(np.isfinite(float(v)) for v in metrics.values())


def test_tuned_alpha_falls_when_entropy_is_above_target():
    learner = _learner(SACLearner, tune_alpha=True, target_entropy=-1e6, alpha_lr=0.1)
    before = learner.alpha.item()
    learner.update(_batch())
    assert learner.alpha.item() < before


@pytest.mark.parametrize(
    "bad",
    [
        {"actor_gradient": "score"},
        {"entropy_estimator": "kde"},
        {"num_action_samples": 0},
        {"actor_gradient": "likelihood_ratio", "num_action_samples": 1},
    ],
)
def test_sspg_refuses_unknown_switch_values(bad):
    with pytest.raises(ValueError):
        _learner(SSPGLearner, **bad)
