"""The actor's three Q-gradient forms: each against a by-hand computation, and none runs away.

`authors_code` is the authors' `-log_pi * Q.detach()` with `a` from rsample and their
`log(1 - tanh(u)^2 + 1e-6)`; `likelihood_ratio` a score-function estimator with the
mean-Q baseline. The exact tanh correction, with no epsilon, makes the authors' loss
unbounded below (|mu| passed 1e4 within 750 updates on InvertedPendulum-v5, and 1e5 by
2000 steps); the epsilon keeps it near 150.
"""

import math

import pytest
import torch
from torch.distributions import Normal

from agents.networks import TanhGaussianPolicy
from agents.sspg import losses
from configs import base
from launch.loggers import read_rows
from launch.training.train import train


def _policy_and_q():
    torch.manual_seed(3)
    policy = TanhGaussianPolicy(3, 2, (8,))
    obs = torch.randn(1, 5, 3)  # One seed: [K, B, D].
    pi = policy(obs, num_samples=4)
    q = (pi.action * torch.tensor([1.5, -0.5])).sum(-1) + 2.0  # A Q with gradient to the actions, [K, N, B].
    return policy, pi, q


def _grads(policy, value):
    return torch.autograd.grad(value.sum(), list(policy.parameters()), retain_graph=True)


def test_authors_code_form_by_hand():
    policy, pi, q = _policy_and_q()
    std = pi.log_std.exp()
    # By hand, as their model.py: Normal(mean, std).log_prob(x_t) - log(1 - tanh(x_t)^2 + 1e-6), x_t from rsample.
    log_pi = (Normal(pi.mean, std).log_prob(pi.pre_tanh) - torch.log(1 - torch.tanh(pi.pre_tanh) ** 2 + 1e-6)).sum(-1)
    expected = (log_pi * q.detach()).mean(-2)
    got = losses.actor_q_term(q, pi, "authors_code")
    torch.testing.assert_close(got, expected)
    for a, b in zip(_grads(policy, got), _grads(policy, expected)):
        torch.testing.assert_close(a, b)


def test_likelihood_ratio_form_is_the_score_function_with_a_mean_baseline():
    policy, pi, q = _policy_and_q()
    u = pi.pre_tanh.detach()
    log_n = Normal(pi.mean, pi.log_std.exp()).log_prob(u).sum(-1)  # Detached samples: only mu, sigma carry gradient.
    expected = (log_n * (q - q.mean(-2, keepdim=True)).detach()).mean(-2)
    got = losses.actor_q_term(q, pi, "likelihood_ratio")
    torch.testing.assert_close(got, expected)
    for a, b in zip(_grads(policy, got), _grads(policy, expected)):
        torch.testing.assert_close(a, b)


def test_reparameterized_form_is_eq_14():
    policy, pi, q = _policy_and_q()
    torch.testing.assert_close(losses.actor_q_term(q, pi, "reparameterized"), q.mean(-2))


@pytest.mark.slow  # Over SLOW_SECONDS in a full run here (tests/durations.txt).
@pytest.mark.parametrize(
    "variant,overrides",
    [("official", {}), ("official", {"agent.actor_gradient": "likelihood_ratio", "agent.num_action_samples": 2})],
    ids=["authors_code", "likelihood_ratio"],
)
def test_the_score_forms_stay_bounded_with_the_closed_form_entropy(tmp_path, variant, overrides):
    # About 1000 updates (the preset updates from a batch on: steps 257 to 1250). With the exact tanh correction
    # in the authors' loss, |mu| passed 1e4 at step 1004 and the actor loss passed -1e4 at step 874 (measured
    # with this test's task, seed and settings, when it was cut from 2000 steps: its commit says how); at step
    # 1250 they were near 2.4e4 and -5e4.
    config = base.make("gym:InvertedPendulum-v5", "forms", variant, num_steps=1250)
    settings = {"start_steps": 1000, "eval_every": 1250, "eval_episodes": 1, "checkpoint_every": 1250}
    base.apply(config, {**settings, "workdir": str(tmp_path / "run"), "progress": False, **overrides})
    train(config)
    _, rows = read_rows(str(tmp_path / "run" / "metrics" / "train.csv"))
    learned = [r for r in rows if r.get("mu_abs_max")]
    assert len(learned) > 10
    assert max(float(r["mu_abs_max"]) for r in learned) < 1e4
    assert max(abs(float(r["actor_loss"])) for r in learned) < 1e4
    assert all(math.isfinite(float(r["critic_loss"])) for r in learned)
