"""What off-policy learners share: networks, optimizers, target updates; and the temperature of SSPG and SAC.

`OffPolicyLearner` is any off-policy actor-critic (TD3 is one); `MaxEntropyLearner` adds
alpha. A subclass writes its `update(batch)` as the algorithm reads in its paper, calling
the steps here; see `agents/sspg/learner.py`, `agents/sac/learner.py`, `agents/td3/learner.py`.

A learner trains K independent seeds at once: every network, alpha and batch carries
a leading seed axis, and each loss is the sum over seeds of that seed's loss, so each
seed's gradient is its own. Adam is elementwise, so one fused step over the stacked
parameters is K independent Adams (`tests/test_seed_axis.py` checks both).
"""

from __future__ import annotations

import abc
import copy
import zlib
from typing import Any

import torch

from agents.compiled import CompiledUpdate
from agents.config import MaxEntropyConfig, OffPolicyConfig
from agents.core import Learner
from agents.networks import LOG_STD_MAX, EnsembleCritic, TanhGaussianPolicy, init_generators
from agents.noise import SeedNoise
from agents.optim import LeanAdam
from agents.precision import autocast
from agents.replay import Batch, ReplayBuffer


class OffPolicyLearner(Learner, abc.ABC):
    """What every off-policy actor-critic has: a policy, a critic ensemble with a Polyak target, their optimizers.

    Its state is registered, not written out: `register(name, obj)` puts a module, an optimizer, a
    tensor or a list of generators into `state_dict` and `load_state_dict` under `name`;
    `learned(tensor)` adds a tensor to `tensors()`, which the finiteness guard checks; and
    `add_target(module)` makes a frozen copy that `update_targets` moves toward it by Polyak
    averaging (the critic's is made here; TD3 adds its target policy the same way). A subclass
    writes `update(batch)` from the steps below, in its paper's order.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        replay: ReplayBuffer,
        config: OffPolicyConfig,
        device: str | torch.device = "cpu",
        *,
        seeds: tuple[int, ...] = (0,),
        precision: str = "float32",
        compile: bool = False,
    ):
        """Args:
        obs_dim, action_dim: the environment's sizes.
        replay: the group's replay, one lane per seed.
        config: the agent's config.
        device: where the networks live.
        seeds: one per member of the group; seed k's initial weights and noise come from `seeds[k]`.
        precision: "float32", or "bfloat16" for the update's matmuls (`agents.precision`).
        compile: run `update` as one compiled graph (`agents.compiled`), from the first `step`.
        """
        self.config = config
        self.device = torch.device(device)
        self.replay = replay
        self.num_seeds = len(seeds)
        self.action_dim = action_dim
        self.batch_size = config.batch_size
        self.gamma = config.gamma
        self.tau = config.tau
        self.autocast = autocast(self.device, precision)
        self._state: dict[str, Any] = {}
        self._learned: list[torch.Tensor] = []
        self._polyak: tuple[list[torch.Tensor], list[torch.Tensor]] = ([], [])
        generators = init_generators(seeds)
        self.policy = self.make_policy(obs_dim, action_dim, config, self.num_seeds, generators).to(self.device)
        check_policy(self.policy, self.num_seeds)
        self.critic = self.make_critic(obs_dim, action_dim, config, self.num_seeds, generators).to(self.device)
        # Each seed's sampling noise from its own generator, seeded from its own stream; the
        # policy draws from them, so seeds stay independent whatever the group.
        self.noise = SeedNoise.derived_from(generators, self.device)
        self.policy.noise = self.noise
        self.actor_optimizer = LeanAdam(self.policy.parameters(), config.actor_lr, self.device)
        self.critic_optimizer = LeanAdam(self.critic.parameters(), config.critic_lr, self.device)
        self.register("policy", self.policy, learned=True)
        self.register("critic", self.critic, learned=True)
        self.target_critic = self.add_target("target_critic", self.critic)
        self.register("actor_optimizer", self.actor_optimizer)
        self.register("critic_optimizer", self.critic_optimizer)
        self.register("noise", self.noise)
        self._critic_params = list(self.critic.parameters())
        self._policy_params = list(self.policy.parameters())
        self.num_updates = 0
        self.reseeded: set[str] = set()  # Generators a checkpoint of another device re-seeded (`load_state_dict`).
        self.compiled = CompiledUpdate(self) if compile else None

    @classmethod
    def make_policy(
        cls, obs_dim: int, action_dim: int, config: OffPolicyConfig, num_seeds: int = 1, generators=None
    ) -> torch.nn.Module:
        """The policy network of K seeds for `config` (a `Policy`: `act`, `num_seeds`, `noise`).

        Its `state_dict` tensors carry the seed axis first (`networks.seed_slice` takes one seed's).
        """
        return TanhGaussianPolicy(
            obs_dim, action_dim, config.hidden, config.log_std_bound, num_seeds, generators, config.init
        )

    @classmethod
    def make_critic(
        cls, obs_dim: int, action_dim: int, config: OffPolicyConfig, num_seeds: int = 1, generators=None
    ) -> torch.nn.Module:
        """The critic ensemble of K seeds for `config`: `critic(obs, action)` is `[K, J, *batch]`.

        J is `config.num_critics`. Whatever it returns is trained by `critic_step`, copied into
        `target_critic`, saved and checked by the guard, all J members alike; the losses reduce
        over J (a minimum in SSPG's, SAC's and TD3's, a subclass's own in its `update`).
        """
        return EnsembleCritic(
            obs_dim, action_dim, config.hidden, config.num_critics, num_seeds, generators, config.init
        )

    @staticmethod
    def policy_state(state: dict[str, Any]) -> dict[str, Any]:
        """The policy's weights inside what `state_dict` returned."""
        return state["policy"]

    # --- Registration: what the checkpoint holds and the guard checks ------------------

    def register(self, name: str, obj: Any, *, learned: bool = False) -> None:
        """Puts `obj` (a module, an optimizer, a tensor, generators) into the learner's state as `name`.

        With `learned`, its tensors (a module's parameters, or the tensor) go to `tensors()` as well.
        """
        if name in self._state:
            raise ValueError(f"{type(self).__name__} registers {name!r} twice.")
        self._state[name] = obj
        if learned:
            self._learned += list(obj.parameters()) if isinstance(obj, torch.nn.Module) else [obj]

    def add_target(self, name: str, module: torch.nn.Module) -> torch.nn.Module:
        """A frozen copy of `module`, registered as `name`, that `update_targets` moves toward it."""
        target = copy.deepcopy(module).requires_grad_(False)
        self.register(name, target, learned=True)
        self._polyak[0].extend(target.parameters())
        self._polyak[1].extend(module.parameters())
        return target

    def tensors(self) -> list[torch.Tensor]:
        """Every learned tensor (networks, targets, a learned alpha), for the finiteness guard."""
        return list(self._learned)

    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {}
        for name, obj in self._state.items():
            if isinstance(obj, torch.Tensor):
                state[name] = obj.detach().clone()
            elif isinstance(obj, list):  # Generators.
                state[name] = [g.get_state() for g in obj]
            else:
                state[name] = obj.state_dict()
        state["num_updates"] = self.num_updates
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name, obj in self._state.items():
            if isinstance(obj, torch.Tensor):
                with torch.no_grad():
                    obj.copy_(state[name])
            elif isinstance(obj, list):
                for g, saved in zip(obj, state[name]):
                    if saved.numel() == g.get_state().numel():
                        g.set_state(saved)
                    else:  # Saved on another device (a CPU generator's state is not a GPU one's): re-seeded from it.
                        g.manual_seed(zlib.crc32(saved.cpu().numpy().tobytes()))
                        self.reseeded.add(name)
            else:
                obj.load_state_dict(state[name])
        self.num_updates = int(state["num_updates"])

    # --- The steps an update is written from ---------------------------------------

    def step(self) -> dict[str, Any]:
        """One update of every seed; metrics are `[K]` tensors, seed k's at index k."""
        batch = self.replay.sample(self.batch_size)
        self.schedule()
        metrics = self.update(batch) if self.compiled is None else self.compiled(batch)
        self.num_updates += 1
        return metrics

    def schedule(self) -> None:
        """Sets, from `num_updates`, the flags the next `update` branches on (TD3's delayed actor).

        Called before every update. An update branches on such a flag rather than on the count
        itself: a compiled update is specialised on the Python values it reads, so a flag gives one
        graph per branch where the count would give one per step (`agents/compiled.py`).
        """

    def noise_key(self) -> tuple:
        """What varies between updates in the draws an update makes, as a compiled update keys its noise tape: by
        default every bool flag of the learner (those `schedule()` sets, as TD3's `actor_turn`). A learner whose
        draws vary with anything else overrides it."""
        return tuple((name, value) for name, value in sorted(vars(self).items()) if type(value) is bool)

    @abc.abstractmethod
    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        """One update of critics, actor and targets from `batch` (`[K, B, ...]`)."""

    def critic_step(self, loss: torch.Tensor) -> None:
        """One Adam step on the critics for the per-seed losses `[K]` (their sum: each seed's gradient is its own)."""
        self.critic_optimizer.zero_grad(set_to_none=True)
        loss.sum().backward(inputs=self._critic_params)
        self.critic_optimizer.step()

    def actor_step(self, loss: torch.Tensor) -> None:
        """One Adam step on the policy for the per-seed losses `[K]`; only the policy's gradients are computed."""
        self.actor_optimizer.zero_grad(set_to_none=True)
        loss.sum().backward(inputs=self._policy_params)
        self.actor_optimizer.step()

    def frozen_critic(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Each critic's `Q_j(s, a)`, `[K, J, *batch]`, for the actor: gradients reach `action`, not the critics.

        The critics are not frozen by toggling `requires_grad` (a compiled update cannot):
        `actor_step` differentiates with respect to the policy's parameters alone.
        """
        with self.autocast():
            return self.critic(obs, action)

    def frozen_critic_q(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """`min_j Q_j(s, a)`, `[K, *batch]` (SSPG's and SAC's actor): `frozen_critic`'s minimum over critics."""
        return self.frozen_critic(obs, action).min(1).values

    @torch.no_grad()
    def update_targets(self) -> None:
        """Polyak averaging `target <- tau * online + (1 - tau) * target` of every target, in one fused op."""
        torch._foreach_lerp_(self._polyak[0], self._polyak[1], self.tau)


class MaxEntropyLearner(OffPolicyLearner):
    """An off-policy learner with a temperature alpha, fixed or tuned toward a target entropy (SSPG, SAC)."""

    config: MaxEntropyConfig

    def __init__(self, obs_dim: int, action_dim: int, replay: ReplayBuffer, config: MaxEntropyConfig, *args, **kw):
        super().__init__(obs_dim, action_dim, replay, config, *args, **kw)
        self.tune_alpha = config.tune_alpha
        te = config.target_entropy
        self.target_entropy = float(-config.target_entropy_scale * action_dim if te is None else te)
        alpha = torch.full((self.num_seeds,), float(config.alpha), device=self.device)
        self.log_alpha = alpha.log().requires_grad_(config.tune_alpha)  # [K]: each seed's own.
        # A fixed alpha of 0 has log alpha = -inf by design; only a learned one can diverge.
        self.register("log_alpha", self.log_alpha, learned=config.tune_alpha)
        self.alpha_optimizer = None
        if config.tune_alpha:
            self.alpha_optimizer = LeanAdam([self.log_alpha], config.alpha_lr, self.device)
            self.register("alpha_optimizer", self.alpha_optimizer)

    @property
    def alpha(self) -> torch.Tensor:
        """Each seed's temperature, `[K]`, detached: losses treat it as a constant."""
        return self.log_alpha.detach().exp()

    def alpha_step(self, entropy: torch.Tensor) -> None:
        """Moves alpha so that the entropy approaches `target_entropy` (SAC's J(alpha))."""
        if not self.tune_alpha:
            return
        loss = (self.log_alpha * (entropy.detach() - self.target_entropy).mean(-1)).sum()  # entropy: [K, B]
        self.alpha_optimizer.zero_grad(set_to_none=True)
        loss.backward(inputs=[self.log_alpha])
        self.alpha_optimizer.step()


ActorCriticLearner = MaxEntropyLearner  # Its name before TD3: what SSPG and SAC share.


class PolicyContractError(TypeError):
    """A policy lacks what the loop, video and render need; the message names what and where it is defined."""


def check_policy(policy: Any, num_seeds: int) -> None:
    """Refuses a policy that is not a `Policy` (`agents/core.py`) for `num_seeds` seeds, in one line."""
    name = type(policy).__name__
    for attribute, what in (("act", "act(obs [K, D], deterministic) -> [K, A]"), ("parameters", "a torch module")):
        if not callable(getattr(policy, attribute, None)):
            raise PolicyContractError(f"the policy {name} has no {attribute}: a Policy needs {what} (agents/core.py).")
    if getattr(policy, "num_seeds", None) != num_seeds:
        raise PolicyContractError(
            f"the policy {name} has num_seeds={getattr(policy, 'num_seeds', None)!r} for a group of {num_seeds}: "
            "a Policy keeps num_seeds, the K of its ensemble (agents/core.py); videos and render need it."
        )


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
