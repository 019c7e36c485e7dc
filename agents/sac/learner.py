"""The SAC learner on the same networks, replay and update steps as SSPG.

Critic target: `y = r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`;
actor: minimise `alpha log pi(a|s) - min_j Q_j(s, a)`; alpha tuned toward
`target_entropy = -|A|` (Haarnoja et al. 2018, "SAC: algorithms and applications").
The math is in `agents/sac/losses.py`.
"""

from __future__ import annotations

import torch

from agents.learning import ActorCriticLearner, per_seed_mean, policy_metrics
from agents.replay import Batch
from agents.sac import losses


class SACLearner(ActorCriticLearner):
    """Soft Actor-Critic with twin critics, Polyak targets and a learned temperature."""

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        b = batch.obs.shape[1]  # batch: [K, B, ...], K seeds.
        alpha = self.alpha[:, None]  # [K, 1]
        with self.autocast():
            pi = self.policy(torch.cat([batch.obs, batch.next_obs], 1))
        here, there = pi.split(b)

        with self.autocast():
            next_q = self.target_critic(batch.next_obs.unsqueeze(1), there.action.detach())
        y = losses.critic_target(
            batch.reward, batch.discount, next_q, there.log_prob.detach(), alpha=alpha, gamma=self.gamma
        )
        with self.autocast():
            q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)

        q_pi = self.frozen_critic_q(batch.obs.unsqueeze(1), here.action)
        actor_loss = losses.actor_loss(q_pi, here.log_prob, alpha=alpha)
        self.actor_step(actor_loss)
        entropy = -here.log_prob.mean(1)  # [K, B]
        self.alpha_step(entropy)

        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": per_seed_mean(entropy),
            "alpha": alpha[:, 0],
            "q": per_seed_mean(q),
            **policy_metrics(here.mean, here.log_std),
        }
