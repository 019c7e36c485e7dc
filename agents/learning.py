"""What SSPG and SAC learners share: networks, optimizers, temperature, target updates.

A subclass writes its `update(batch)` as the algorithm reads in its paper, calling
the steps here; see `agents/sspg/learner.py` and `agents/sac/learner.py`.
"""

from __future__ import annotations

import abc
import copy
import dataclasses
from typing import Any

import torch

from agents.core import Learner
from agents.networks import TanhGaussianPolicy, TwinCritic
from agents.optim import LeanAdam
from agents.replay import Batch, ReplayBuffer


@dataclasses.dataclass
class ActorCriticConfig:
    """The hyperparameters SSPG and SAC share; defaults follow the authors' code.

    Attributes:
      hidden: hidden layer sizes of the policy and of each critic.
      n_step: transitions span this many steps (the adder's n-step return).
      replay_size: replay capacity in observation slots.
      min_replay: learning starts once replay holds max(batch_size, min_replay) transitions.
      updates_per_step: learner steps per environment step (fractions accumulate).
      alpha: the temperature (the initial one when tuned).
      tune_alpha: learn alpha toward `target_entropy` (None: -|A|).
    """

    name: str = ""
    hidden: tuple[int, ...] = (256, 256)
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    alpha_lr: float = 3e-4
    batch_size: int = 256
    gamma: float = 0.99
    tau: float = 0.005
    alpha: float = 0.2
    tune_alpha: bool = False
    target_entropy: float | None = None
    n_step: int = 1
    replay_size: int = 1_000_000
    min_replay: int = 256
    updates_per_step: float = 1.0


class ActorCriticLearner(Learner, abc.ABC):
    """A tanh-Gaussian policy, twin critics with Polyak targets and a temperature alpha."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        replay: ReplayBuffer,
        *,
        hidden: tuple[int, ...] = (256, 256),
        actor_lr: float = 3e-4,
        critic_lr: float = 3e-4,
        alpha_lr: float = 3e-4,
        batch_size: int = 256,
        gamma: float = 0.99,
        tau: float = 0.005,
        alpha: float = 0.2,
        tune_alpha: bool = False,
        target_entropy: float | None = None,
        device: str | torch.device = "cpu",
    ):
        self.device = torch.device(device)
        self.replay = replay
        self.batch_size = batch_size
        self.gamma = gamma
        self.tau = tau
        self.policy = TanhGaussianPolicy(obs_dim, action_dim, tuple(hidden)).to(self.device)
        self.critic = TwinCritic(obs_dim, action_dim, tuple(hidden)).to(self.device)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = LeanAdam(self.policy.parameters(), actor_lr, self.device)
        self.critic_optimizer = LeanAdam(self.critic.parameters(), critic_lr, self.device)
        self.tune_alpha = tune_alpha
        self.target_entropy = float(-action_dim if target_entropy is None else target_entropy)
        self.log_alpha = torch.tensor(float(alpha), device=self.device).log().requires_grad_(tune_alpha)
        self.alpha_optimizer = LeanAdam([self.log_alpha], alpha_lr, self.device) if tune_alpha else None
        self._critic_params = list(self.critic.parameters())
        self._target_params = list(self.target_critic.parameters())
        self.num_updates = 0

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
