"""What SSPG and SAC learners share: networks, optimizers, temperature, target updates.

A subclass writes its `update(batch)` as the algorithm reads in its paper, calling
the steps here; see `agents/sspg/learner.py` and `agents/sac/learner.py`.
"""

from __future__ import annotations

import abc
import copy
from typing import Any

import torch

from agents.config import ActorCriticConfig
from agents.core import Learner
from agents.networks import LOG_STD_MAX, TanhGaussianPolicy, TwinCritic
from agents.optim import LeanAdam
from agents.replay import Batch, ReplayBuffer


class ActorCriticLearner(Learner, abc.ABC):
    """A tanh-Gaussian policy, twin critics with Polyak targets and a temperature alpha."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        replay: ReplayBuffer,
        config: ActorCriticConfig,
        device: str | torch.device = "cpu",
    ):
        self.config = config
        self.device = torch.device(device)
        self.replay = replay
        self.batch_size = config.batch_size
        self.gamma = config.gamma
        self.tau = config.tau
        self.policy = self.make_policy(obs_dim, action_dim, config).to(self.device)
        self.critic = TwinCritic(obs_dim, action_dim, config.hidden).to(self.device)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = LeanAdam(self.policy.parameters(), config.actor_lr, self.device)
        self.critic_optimizer = LeanAdam(self.critic.parameters(), config.critic_lr, self.device)
        self.tune_alpha = config.tune_alpha
        te = config.target_entropy
        self.target_entropy = float(-action_dim if te is None else te)
        alpha = torch.tensor(float(config.alpha), device=self.device)
        self.log_alpha = alpha.log().requires_grad_(config.tune_alpha)
        self.alpha_optimizer = LeanAdam([self.log_alpha], config.alpha_lr, self.device) if config.tune_alpha else None
        self._critic_params = list(self.critic.parameters())
        self._target_params = list(self.target_critic.parameters())
        self.num_updates = 0

    @classmethod
    def make_policy(cls, obs_dim: int, action_dim: int, config: ActorCriticConfig) -> torch.nn.Module:
        """The policy network for `config`; a learner with another policy class overrides this."""
        return TanhGaussianPolicy(obs_dim, action_dim, config.hidden, config.log_std_bound)

    @staticmethod
    def policy_state(state: dict[str, Any]) -> dict[str, Any]:
        """The policy's weights inside what `state_dict` returned."""
        return state["policy"]

    def tensors(self) -> list[torch.Tensor]:
        """Every learned tensor (networks, targets, alpha), for the finiteness guard."""
        nets = (self.policy, self.critic, self.target_critic)
        # A fixed alpha of 0 has log alpha = -inf by design; only a learned one can diverge.
        return [p for net in nets for p in net.parameters()] + ([self.log_alpha] if self.tune_alpha else [])

    @property
    def alpha(self) -> torch.Tensor:
        """The temperature, detached: losses treat it as a constant."""
        return self.log_alpha.detach().exp()

    def step(self) -> dict[str, Any]:
        metrics = self.update(self.replay.sample(self.batch_size))
        self.num_updates += 1
        return metrics

    @abc.abstractmethod
    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        """One update of critics, actor, temperature and targets from `batch`."""

    # --- The steps an update is written from ---------------------------------------

    def critic_step(self, loss: torch.Tensor) -> None:
        self.critic_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.critic_optimizer.step()

    def actor_step(self, loss: torch.Tensor) -> None:
        self.actor_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.actor_optimizer.step()

    def frozen_critic_q(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """`min_j Q_j(s, a)` for the actor: gradients reach `action`, not the critic weights."""
        for p in self._critic_params:
            p.requires_grad_(False)
        try:
            return self.critic(obs, action).min(0).values
        finally:
            for p in self._critic_params:
                p.requires_grad_(True)

    def alpha_step(self, entropy: torch.Tensor) -> None:
        """Moves alpha so that the entropy approaches `target_entropy` (SAC's J(alpha))."""
        if not self.tune_alpha:
            return
        loss = self.log_alpha * (entropy.detach() - self.target_entropy).mean()
        self.alpha_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.alpha_optimizer.step()

    @torch.no_grad()
    def update_targets(self) -> None:
        """Polyak averaging `target <- tau * online + (1 - tau) * target`, in one fused op."""
        torch._foreach_lerp_(self._target_params, self._critic_params, self.tau)

    # --- Checkpoints ---------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        state = {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "target_critic": self.target_critic.state_dict(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "num_updates": self.num_updates,
        }
        if self.alpha_optimizer is not None:
            state["alpha_optimizer"] = self.alpha_optimizer.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state["policy"])
        self.critic.load_state_dict(state["critic"])
        self.target_critic.load_state_dict(state["target_critic"])
        self.actor_optimizer.load_state_dict(state["actor_optimizer"])
        self.critic_optimizer.load_state_dict(state["critic_optimizer"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        if self.alpha_optimizer is not None:
            self.alpha_optimizer.load_state_dict(state["alpha_optimizer"])
        self.num_updates = int(state["num_updates"])


def policy_metrics(mean: torch.Tensor, log_std: torch.Tensor) -> dict[str, torch.Tensor]:
    """The policy's mean log-std, the fraction of its dimensions at the upper bound, and its largest |mu|."""
    log_std = log_std.detach()
    return {
        "log_std": log_std.mean(),
        "log_std_at_max": (log_std >= LOG_STD_MAX - 1e-3).float().mean(),
        "mu_abs_max": mean.detach().abs().max(),
    }
