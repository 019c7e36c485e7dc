"""The SSPG learner: one update is Algorithm 1, lines 17-26.

Read beside `agents/sspg/losses.py` (H(s'), eq. 13-16 and the actor objective) and
`agents/sspg/config.py` (every switch and its default).
"""

from __future__ import annotations

import torch

from agents.learning import ActorCriticLearner, per_seed_mean, policy_metrics
from agents.replay import Batch
from agents.sspg import losses
from agents.sspg.config import SSPGConfig


class SSPGLearner(ActorCriticLearner):
    """Soft Stochastic Policy Gradient with twin critics and Polyak targets."""

    config: SSPGConfig

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        cfg = self.config
        n, b = cfg.num_action_samples, batch.obs.shape[1]  # batch: [K, B, ...], K seeds.
        alpha = self.alpha[:, None]  # [K, 1]: each seed's own.
        # Line 18: N actions per state. One policy pass serves s (actor) and s' (critic
        # target and H(s')); the critic step in between does not touch the policy.
        needs_log_prob = cfg.entropy_estimator == "sample"
        with self.autocast():
            pi = self.policy(torch.cat([batch.obs, batch.next_obs], 1), num_samples=n, with_log_prob=needs_log_prob)
        here, there = pi.split(b)
        next_entropy = losses.next_state_entropy(there, cfg.entropy_estimator)
        mask = (batch.discount > 0).float() if cfg.mask_entropy_at_termination else 1.0

        # Lines 19-20: the critic regresses onto eq. 15 (or 16).
        with self.autocast():
            next_q = self.target_critic(_per_sample(batch.next_obs, n), there.action.detach())
        y = losses.critic_target(
            batch.reward,
            batch.discount,
            next_q,
            next_entropy.detach(),
            alpha=alpha,
            gamma=self.gamma,
            entropy_in_critic_target=cfg.entropy_in_critic_target,
            entropy_mask=mask,
        )
        with self.autocast():
            q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)

        # Lines 21-23: the actor maximises eq. 14 plus alpha * H(s') (Theorem 4.1).
        q_pi = self.frozen_critic_q(_per_sample(batch.obs, n), here.action)
        q_term = losses.actor_q_term(q_pi, here, cfg.actor_gradient)
        actor_loss = losses.actor_loss(q_term, next_entropy, alpha=alpha, entropy_mask=mask)
        self.actor_step(actor_loss)
        self.alpha_step(next_entropy)

        # Lines 25-26: Polyak targets, every update.
        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": per_seed_mean(next_entropy),
            "alpha": alpha[:, 0],
            "q": per_seed_mean(q),
            **policy_metrics(here.mean, here.log_std),
        }


def _per_sample(obs: torch.Tensor, n: int) -> torch.Tensor:
    """`[K, B, D]` states as `[K, N, B, D]`, one per policy sample (a view)."""
    return obs.unsqueeze(1).expand(-1, n, -1, -1)
