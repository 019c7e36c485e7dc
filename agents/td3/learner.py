"""The TD3 learner: one update is Algorithm 1 of Fujimoto et al. (2018), on the shared off-policy steps.

Read beside `agents/td3/losses.py` (the target, the smoothing, the actor) and `agents/td3/config.py`.
"""

from __future__ import annotations

import torch

from agents.learning import OffPolicyLearner, per_seed_mean
from agents.networks import DeterministicPolicy, seeded_normal
from agents.replay import Batch
from agents.td3 import losses
from agents.td3.config import TD3Config


class TD3Learner(OffPolicyLearner):
    """Twin critics, a deterministic policy with a target copy, and delayed policy and target updates."""

    config: TD3Config

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.target_policy = self.add_target("target_policy", self.policy)  # Moves with the target critics.
        # The last delayed update's actor loss, logged at the updates between: saved, so a resumed run logs it too.
        self.last_actor_loss = torch.zeros(self.num_seeds, device=self.device)
        self.register("last_actor_loss", self.last_actor_loss)
        self.actor_turn = True  # Whether this update is one of the delayed actor's (set by `schedule`).

    @classmethod
    def make_policy(cls, obs_dim, action_dim, config: TD3Config, num_seeds=1, generators=None):
        return DeterministicPolicy(
            obs_dim, action_dim, config.hidden, config.exploration_noise, num_seeds, generators, config.init
        )

    def schedule(self) -> None:
        self.actor_turn = self.num_updates % self.config.policy_delay == 0

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        cfg = self.config
        # The critics regress onto r + gamma d min_j Qbar_j(s', a'), a' the smoothed target action.
        with torch.no_grad(), self.autocast():
            target_action = self.target_policy(batch.next_obs)
        eps = seeded_normal(target_action.shape, self.noise, target_action)  # Seed k's from its own generator.
        next_action = losses.smoothed_target_action(
            target_action, eps, policy_noise=cfg.policy_noise, noise_clip=cfg.noise_clip
        )
        with torch.no_grad(), self.autocast():
            next_q = self.target_critic(batch.next_obs, next_action)
        y = losses.critic_target(batch.reward, batch.discount, next_q, gamma=self.gamma)
        with self.autocast():
            q = self.critic(batch.obs, batch.action)
        critic_loss = losses.critic_loss(q, y)
        self.critic_step(critic_loss)

        # Every policy_delay updates: the actor ascends Q_1(s, pi(s)), then every target moves.
        if self.actor_turn:
            with self.autocast():
                action = self.policy(batch.obs)
            q1 = self.frozen_critic(batch.obs, action)[:, 0]
            actor_loss = losses.actor_loss(q1)
            self.actor_step(actor_loss)
            self.update_targets()
            self.last_actor_loss.copy_(actor_loss.detach())
        return {"critic_loss": critic_loss.detach(), "actor_loss": self.last_actor_loss.clone(), "q": per_seed_mean(q)}

    def load_state_dict(self, state):
        # A checkpoint from before the last actor loss was saved: it logs 0 until the next actor update.
        state = {"last_actor_loss": torch.zeros(self.num_seeds), **state}
        super().load_state_dict(state)
