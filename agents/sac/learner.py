"""The SAC learner on the same networks, replay and update steps as SSPG.

Critic target: `y = r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`;
actor: minimise `alpha log pi(a|s) - min_j Q_j(s, a)`; alpha tuned toward
`target_entropy = -|A|` (Haarnoja et al. 2018, "SAC: algorithms and applications").
"""

from __future__ import annotations

import dataclasses

import torch

from agents.learning import ActorCriticConfig, ActorCriticLearner
from agents.replay import Batch


@dataclasses.dataclass
class SACConfig(ActorCriticConfig):
    """SAC's hyperparameters: the shared ones, with alpha learned from 1.0 toward -|A|."""

    name: str = "sac"
    alpha: float = 1.0
    tune_alpha: bool = True


def critic_target(reward, discount, next_q, next_log_prob, *, alpha, gamma) -> torch.Tensor:
    """`r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`, `[B]`, without gradient."""
    with torch.no_grad():
        next_v = (next_q.min(0).values - alpha * next_log_prob).mean(0)
        return reward + gamma * discount * next_v


class SACLearner(ActorCriticLearner):
    """Soft Actor-Critic with twin critics, Polyak targets and a learned temperature."""

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        b = batch.obs.shape[0]
        alpha = self.alpha
        pi = self.policy(torch.cat([batch.obs, batch.next_obs]))
        log_prob, next_log_prob = pi.log_prob[:, :b], pi.log_prob[:, b:]

        next_q = self.target_critic(batch.next_obs.unsqueeze(0), pi.action[:, b:].detach())
        y = critic_target(batch.reward, batch.discount, next_q, next_log_prob.detach(), alpha=alpha, gamma=self.gamma)
        q = self.critic(batch.obs, batch.action)
        critic_loss = (q - y).square().mean(-1).sum()
        self.critic_step(critic_loss)

        q_pi = self.frozen_critic_q(batch.obs.unsqueeze(0), pi.action[:, :b])
        actor_loss = (alpha * log_prob - q_pi).mean()
        self.actor_step(actor_loss)
        self.alpha_step(-log_prob)

        self.update_targets()
        return {
            "critic_loss": critic_loss.detach(),
            "actor_loss": actor_loss.detach(),
            "entropy": -log_prob.detach().mean(),
            "alpha": alpha,
            "q": q.detach().mean(),
        }
