"""The SSPG learner: one update is Algorithm 1, lines 17-26.

Read beside `agents/sspg/losses.py`, which holds eq. 13-16 and the actor objective.
"""

from __future__ import annotations

import dataclasses

import torch

from agents.learning import ActorCriticConfig, ActorCriticLearner
from agents.networks import gaussian_entropy
from agents.replay import Batch
from agents.sspg import losses

ENTROPY_ESTIMATORS = ("gaussian", "sample")
ACTOR_GRADIENTS = ("reparameterized", "likelihood_ratio")


@dataclasses.dataclass
class SSPGConfig(ActorCriticConfig):
    """SSPG's hyperparameters; defaults follow the paper, then the authors' code.

    The shared ones are `ActorCriticConfig`'s. SSPG's own:
      num_action_samples: N of eq. 13-15, policy samples per state (authors' code: 1).
      entropy_in_critic_target: eq. 15 (True, authors' code) or eq. 16/17 (False).
      actor_gradient: "reparameterized" (eq. 14) or "likelihood_ratio" (authors' code).
      entropy_estimator: "sample", `-mean_i log pi(a_i|s')`, the entropy of the policy
        that acts (tanh-squashed) as eq. 7 defines it; or "gaussian", the closed form of
        section 6.1, exact for the pre-tanh Gaussian (authors' code). The closed form is
        unbounded in sigma while the squashed policy's entropy is not, so `alpha * H(s')`
        drives log-std to its clamp (RESULTS.md); hence the default.
      mask_entropy_at_termination: drop `alpha H(s')` at terminal `s'` (authors': False).

    `alpha` is fixed at 0.2 as the authors' (0.1 for their Humanoid).
    """

    name: str = "sspg"
    num_action_samples: int = 1
    entropy_in_critic_target: bool = True
    actor_gradient: str = "reparameterized"
    entropy_estimator: str = "sample"
    mask_entropy_at_termination: bool = False


class SSPGLearner(ActorCriticLearner):
    """Soft Stochastic Policy Gradient with twin critics and Polyak targets."""

    def __init__(
        self,
        obs_dim,
        action_dim,
        replay,
        *,
        num_action_samples: int = 1,
        entropy_in_critic_target: bool = True,
        actor_gradient: str = "reparameterized",
        entropy_estimator: str = "sample",
        mask_entropy_at_termination: bool = False,
        **kwargs,
    ):
        if num_action_samples < 1:
            raise ValueError(f"num_action_samples must be >= 1, got {num_action_samples}.")
        if actor_gradient not in ACTOR_GRADIENTS:
            raise ValueError(f"actor_gradient must be one of {ACTOR_GRADIENTS}, got {actor_gradient!r}.")
        if entropy_estimator not in ENTROPY_ESTIMATORS:
            raise ValueError(f"entropy_estimator must be one of {ENTROPY_ESTIMATORS}, got {entropy_estimator!r}.")
        super().__init__(obs_dim, action_dim, replay, **kwargs)
        self.num_action_samples = num_action_samples
        self.entropy_in_critic_target = entropy_in_critic_target
        self.actor_gradient = actor_gradient
        self.entropy_estimator = entropy_estimator
        self.mask_entropy_at_termination = mask_entropy_at_termination

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        n, b = self.num_action_samples, batch.obs.shape[0]
        alpha = self.alpha
        # Line 18: N actions per state. One policy pass serves s (actor) and s' (critic
        # target and H(s')); the critic step in between does not touch the policy.
        needs_log_prob = self.entropy_estimator == "sample" or self.actor_gradient == "likelihood_ratio"
        pi = self.policy(torch.cat([batch.obs, batch.next_obs]), num_samples=n, with_log_prob=needs_log_prob)
        actions, next_actions = pi.action[:, :b], pi.action[:, b:]
        if self.entropy_estimator == "gaussian":
            next_entropy = gaussian_entropy(pi.log_std[b:])  # 0.5 * sum log(2 pi e sigma^2), section 6.1
        else:
            next_entropy = -pi.log_prob[:, b:].mean(0)
        mask = (batch.discount > 0).float() if self.mask_entropy_at_termination else 1.0

        # Lines 19-20: the critic regresses onto eq. 15 (or 16).
        next_obs = batch.next_obs.expand(n, -1, -1)
        next_q = self.target_critic(next_obs, next_actions.detach())
        y = losses.critic_target(
            batch.reward,
            batch.discount,
            next_q,
            next_entropy.detach(),
            alpha=alpha,
            gamma=self.gamma,
            entropy_in_critic_target=self.entropy_in_critic_target,
            entropy_mask=mask,
        )
        q = self.critic(batch.obs, batch.action)
        # Both critics' mean squared errors, summed as the authors' code (eq. 15 without its 1/2).
        critic_loss = (q - y).square().mean(-1).sum()
        self.critic_step(critic_loss)

        # Lines 21-23: the actor maximises eq. 14 plus alpha * H(s') (Theorem 4.1).
        q_pi = self.frozen_critic_q(batch.obs.expand(n, -1, -1), actions)
        actor_loss = losses.actor_loss(
            q_pi,
            None if pi.log_prob is None else pi.log_prob[:, :b],
            next_entropy,
            alpha=alpha,
            actor_gradient=self.actor_gradient,
            entropy_mask=mask,
        )
        self.actor_step(actor_loss)
        self.alpha_step(next_entropy)

        # Lines 25-26: Polyak targets, every update.
        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": next_entropy.detach().mean(),
            "alpha": alpha,
            "q": q.detach().mean(),
        }
