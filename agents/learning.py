"""What SSPG and SAC learners share: networks, optimizers, temperature, target updates.

A subclass writes its `update(batch)` as the algorithm reads in its paper, calling
the steps here; see `agents/sspg/learner.py` and `agents/sac/learner.py`.

A learner trains K independent seeds at once: every network, alpha and batch carries
a leading seed axis, and each loss is the sum over seeds of that seed's loss, so each
seed's gradient is its own. Adam is elementwise, so one fused step over the stacked
parameters is K independent Adams (`tests/test_seed_axis.py` checks both).
"""

from __future__ import annotations

import abc
import copy
from typing import Any

import torch

from agents.config import ActorCriticConfig
from agents.core import Learner
from agents.networks import LOG_STD_MAX, TanhGaussianPolicy, TwinCritic, init_generators
from agents.optim import LeanAdam
from agents.precision import autocast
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
        *,
        seeds: tuple[int, ...] = (0,),
        precision: str = "float32",
    ):
        """Args:
        obs_dim, action_dim: the environment's sizes.
        replay: the group's replay, one lane per seed.
        config: the agent's config.
        device: where the networks live.
        seeds: one per member of the group; seed k's initial weights and noise come from `seeds[k]`.
        precision: "float32", or "bfloat16" for the update's matmuls (`agents.precision`).
        """
        self.config = config
        self.device = torch.device(device)
        self.replay = replay
        self.num_seeds = len(seeds)
        self.batch_size = config.batch_size
        self.gamma = config.gamma
        self.tau = config.tau
        self.autocast = autocast(self.device, precision)
        generators = init_generators(seeds)
        self.policy = self.make_policy(obs_dim, action_dim, config, self.num_seeds, generators).to(self.device)
        self.critic = TwinCritic(obs_dim, action_dim, config.hidden, num_seeds=self.num_seeds, generators=generators)
        self.critic = self.critic.to(self.device)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        # Each seed's sampling noise from its own generator, seeded from its own stream; the
        # policy draws from them (a policy class of another agent may ignore them).
        self.noise = [
            torch.Generator(self.device).manual_seed(int(torch.randint(2**62, (), generator=g))) for g in generators
        ]
        self.policy.noise = self.noise
        self.actor_optimizer = LeanAdam(self.policy.parameters(), config.actor_lr, self.device)
        self.critic_optimizer = LeanAdam(self.critic.parameters(), config.critic_lr, self.device)
        self.tune_alpha = config.tune_alpha
        te = config.target_entropy
        self.target_entropy = float(-action_dim if te is None else te)
        alpha = torch.full((self.num_seeds,), float(config.alpha), device=self.device)
        self.log_alpha = alpha.log().requires_grad_(config.tune_alpha)  # [K]: each seed's own.
        self.alpha_optimizer = LeanAdam([self.log_alpha], config.alpha_lr, self.device) if config.tune_alpha else None
        self._critic_params = list(self.critic.parameters())
        self._target_params = list(self.target_critic.parameters())
        self.num_updates = 0

    @classmethod
    def make_policy(
        cls, obs_dim: int, action_dim: int, config: ActorCriticConfig, num_seeds: int = 1, generators=None
    ) -> torch.nn.Module:
        """The policy network of K seeds for `config`; a learner with another policy class overrides this.

        Its `state_dict` tensors carry the seed axis first (`networks.seed_slice` takes one seed's).
        """
        return TanhGaussianPolicy(obs_dim, action_dim, config.hidden, config.log_std_bound, num_seeds, generators)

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
        """Each seed's temperature, `[K]`, detached: losses treat it as a constant."""
        return self.log_alpha.detach().exp()

    def step(self) -> dict[str, Any]:
        """One update of every seed; metrics are `[K]` tensors, seed k's at index k."""
        metrics = self.update(self.replay.sample(self.batch_size))
        self.num_updates += 1
        return metrics

    @abc.abstractmethod
    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        """One update of critics, actor, temperature and targets from `batch` (`[K, B, ...]`)."""

    # --- The steps an update is written from ---------------------------------------

    def critic_step(self, loss: torch.Tensor) -> None:
        """One Adam step on the critics for the per-seed losses `[K]` (their sum: each seed's gradient is its own)."""
        self.critic_optimizer.zero_grad(set_to_none=True)
        loss.sum().backward()
        self.critic_optimizer.step()

    def actor_step(self, loss: torch.Tensor) -> None:
        """One Adam step on the policy for the per-seed losses `[K]`."""
        self.actor_optimizer.zero_grad(set_to_none=True)
        loss.sum().backward()
        self.actor_optimizer.step()

    def frozen_critic_q(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """`min_j Q_j(s, a)`, `[K, *batch]`, for the actor: gradients reach `action`, not the critic weights."""
        for p in self._critic_params:
            p.requires_grad_(False)
        try:
            with self.autocast():
                return self.critic(obs, action).min(1).values
        finally:
            for p in self._critic_params:
                p.requires_grad_(True)

    def alpha_step(self, entropy: torch.Tensor) -> None:
        """Moves alpha so that the entropy approaches `target_entropy` (SAC's J(alpha))."""
        if not self.tune_alpha:
            return
        loss = (self.log_alpha * (entropy.detach() - self.target_entropy).mean(-1)).sum()  # entropy: [K, B]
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
            "noise": [g.get_state() for g in self.noise],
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
        for g, noise_state in zip(self.noise, state["noise"]):
            g.set_state(noise_state)
        if self.alpha_optimizer is not None:
            self.alpha_optimizer.load_state_dict(state["alpha_optimizer"])
        self.num_updates = int(state["num_updates"])


def per_seed_mean(x: torch.Tensor) -> torch.Tensor:
    """The mean over every axis but the leading seed axis, `[K]`, detached."""
    return x.detach().flatten(1).mean(1)


def policy_metrics(mean: torch.Tensor, log_std: torch.Tensor) -> dict[str, torch.Tensor]:
    """Per seed, `[K]`: the policy's mean log-std, the fraction of its dimensions at the bound, its largest |mu|."""
    log_std = log_std.detach()
    return {
        "log_std": per_seed_mean(log_std),
        "log_std_at_max": per_seed_mean((log_std >= LOG_STD_MAX - 1e-3).float()),
        "mu_abs_max": mean.detach().abs().flatten(1).max(1).values,
    }
