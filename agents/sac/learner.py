"""The SAC learner on the same networks, replay and update steps as SSPG.

Critic target: `y = r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`;
actor: minimise `alpha log pi(a|s) - min_j Q_j(s, a)`; alpha tuned toward
`target_entropy = -|A|` (Haarnoja et al. 2018, "SAC: algorithms and applications").
The math is in `agents/sac/losses.py`.
"""

from __future__ import annotations

import torch

from agents.learning import ActorCriticLearner, policy_metrics
from agents.replay import Batch
from agents.sac import losses


class SACLearner(ActorCriticLearner):
    """Soft Actor-Critic with twin critics, Polyak targets and a learned temperature."""

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        b = batch.obs.shape[0]
        alpha = self.alpha
        pi = self.policy(torch.cat([batch.obs, batch.next_obs]))
        log_prob, next_log_prob = pi.log_prob[:, :b], pi.log_prob[:, b:]

        next_q = self.target_critic(batch.next_obs.unsqueeze(0), pi.action[:, b:].detach())
        y = losses.critic_target(
            batch.reward, batch.discount, next_q, next_log_prob.detach(), alpha=alpha, gamma=self.gamma
        )
        q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)

        q_pi = self.frozen_critic_q(batch.obs.unsqueeze(0), pi.action[:, :b])
        actor_loss = losses.actor_loss(q_pi, log_prob, alpha=alpha)
        self.actor_step(actor_loss)
        self.alpha_step(-log_prob)

        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": -log_prob.detach().mean(),
            "alpha": alpha,
            "q": q.detach().mean(),
            **policy_metrics(pi.mean[:b], pi.log_std[:b]),
        }
