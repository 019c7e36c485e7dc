"""Networks shared by the agents: a tanh-squashed Gaussian policy, a deterministic one, and a critic ensemble.

Every network is an ensemble with a leading seed axis K (one member per independent
seed of a group; K = 1 for a single run), evaluated as one batched matmul per layer.
The critics are K x J members (J = 2, the twin critics, by default). Each member is initialised from its own seed's
generator, so seed s starts from the same weights in any group.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

from agents.config import INITS
from agents.noise import SeedNoise, draw_normal

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # The clamp of the authors' code (and pytorch-soft-actor-critic).
TANH_LOG_STD_MIN = -5.0  # The tanh bound's floor, as pytorch_sac's [-5, 2]: log-std starts near -1.5.
_HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
_LOG2 = math.log(2.0)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    """`H = 0.5 * sum log(2 pi e sigma^2)` of a diagonal Gaussian (paper section 6.1).

    Differentiable in `log_std`; the last axis is summed.
    """
    return log_std.sum(-1) + log_std.shape[-1] * (0.5 + _HALF_LOG_2PI)


def init_generators(seeds: Sequence[int]) -> list[torch.Generator]:
    """One CPU generator per seed, for its members' initial weights (consumed in build order)."""
    return [torch.Generator().manual_seed(int(seed)) for seed in seeds]


class EnsembleMLP(nn.Module):
    """`E` independent ReLU MLPs of the same sizes; input `[E, M, in]`, output `[E, M, out]`.

    Weights are `[E, in, out]`, so a layer is one `baddbmm` for all members. `init` is
    "xavier" (Xavier-uniform weights, U(+-sqrt(6 / (in + out))), and zero biases: the authors'
    code; not what `nn.Linear` does) or "torch" (`nn.Linear`'s own default, as SB3 and CleanRL:
    weights and biases U(+-1 / sqrt(in))).
    """

    def __init__(
        self,
        num_members: int,
        sizes: Sequence[int],
        generators: Sequence[torch.Generator] | None = None,
        init: str = "xavier",
    ):
        super().__init__()
        if init not in INITS:
            raise ValueError(f"init must be one of {', '.join(INITS)}, got {init!r}.")
        per_seed = 1 if generators is None else num_members // len(generators)
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            weight = torch.empty(num_members, fan_in, fan_out)
            bias = torch.zeros(num_members, 1, fan_out)
            for e, (w, b) in enumerate(zip(weight, bias)):
                g = None if generators is None else generators[e // per_seed]
                if init == "xavier":
                    nn.init.xavier_uniform_(w.T, generator=g)
                else:  # nn.Linear.reset_parameters, its draws in its [out, in] order: U(+-1/sqrt(fan_in)).
                    w.copy_(nn.init.kaiming_uniform_(torch.empty(fan_out, fan_in), a=math.sqrt(5), generator=g).T)
                    nn.init.uniform_(b, -1 / math.sqrt(fan_in), 1 / math.sqrt(fan_in), generator=g)
            self.weights.append(nn.Parameter(weight))
            self.biases.append(nn.Parameter(bias))
        self.num_members = num_members
        # (weight, bias) per layer, read once: indexing a ParameterList costs more than the ops.
        self._layers = tuple(zip(self.weights, self.biases))

    def _apply(self, fn, recurse=True):
        module = super()._apply(fn, recurse)
        self._layers = tuple(zip(self.weights, self.biases))  # In case `.to()` made new Parameters.
        return module

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        *hidden, (w_out, b_out) = self._layers
        for w, b in hidden:
            x = F.relu(torch.baddbmm(b, x, w), inplace=True)  # In place: saves an allocation per layer.
        if w_out.shape[-1] == 1 and x.dtype == w_out.dtype:
            # One output unit in float32: a dot product, which on the CPU costs about half of a
            # one-column bmm forward and backward (whose backward copies operands for a rank-1
            # product). Not under bfloat16 autocast: there the product would promote the
            # activations to float32 (a pass over them each way, about 4x the bfloat16 bmm).
            out = ((x * w_out.mT).sum(-1) + b_out[..., 0]).unsqueeze(-1)
        else:
            out = torch.baddbmm(b_out, x, w_out)
        # Under bfloat16 autocast the matmuls ran in bfloat16; what follows them is computed
        # in the weights' precision (a no-op without autocast).
        return out.to(w_out.dtype)


class PolicyOutput(NamedTuple):
    """Samples of the policy at a batch of states, per seed.

    Attributes:
      action: `tanh(u)`, shape `[K, num_samples, batch, action_dim]`.
      log_prob: log density of `action` under the squashed distribution, `[K, num_samples, batch]`
        (None when not asked for).
      log_std: the pre-tanh Gaussian's log-std, bounded, `[K, batch, action_dim]` (for its
        closed-form entropy, `gaussian_entropy(log_std)`).
      mean: the pre-tanh Gaussian's mean `mu`, `[K, batch, action_dim]`.
      pre_tanh: the reparameterised sample `u = mu + sigma eps`, `[K, num_samples, batch, action_dim]`.
    """

    action: torch.Tensor
    log_prob: torch.Tensor | None
    log_std: torch.Tensor
    mean: torch.Tensor
    pre_tanh: torch.Tensor

    def split(self, b: int) -> tuple[PolicyOutput, PolicyOutput]:
        """The parts at the first `b` states and at the rest (one pass over `cat(s, s')`)."""
        lp = self.log_prob
        head = PolicyOutput(
            self.action[:, :, :b],
            None if lp is None else lp[..., :b],
            self.log_std[:, :b],
            self.mean[:, :b],
            self.pre_tanh[:, :, :b],
        )
        tail = PolicyOutput(
            self.action[:, :, b:],
            None if lp is None else lp[..., b:],
            self.log_std[:, b:],
            self.mean[:, b:],
            self.pre_tanh[:, :, b:],
        )
        return head, tail


def gaussian_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """`sum log N(u; mu, sigma)` over the last axis."""
    return (-0.5 * ((u - mean) / log_std.exp()).square() - log_std - _HALF_LOG_2PI).sum(-1)


def tanh_log_det(u: torch.Tensor) -> torch.Tensor:
    """`sum log(1 - tanh(u)^2)` over the last axis, in its exact, stable form."""
    return (2.0 * (_LOG2 - u - F.softplus(-2.0 * u))).sum(-1)


class TanhGaussianPolicy(nn.Module):
    """K Gaussians with state-dependent mean and log-std, squashed by tanh into [-1, 1].

    Sampling noise comes from `noise` (one generator per seed, the learner's) when set,
    so each seed's draws are its own whatever the group; else from torch's global RNG.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden: tuple[int, ...] = (256, 256),
        log_std_bound: str = "clamp",
        num_seeds: int = 1,
        generators: Sequence[torch.Generator] | None = None,
        init: str = "xavier",
    ):
        super().__init__()
        if log_std_bound not in ("clamp", "tanh"):
            raise ValueError(f"log_std_bound must be 'clamp' or 'tanh', got {log_std_bound!r}.")
        self.action_dim = action_dim
        self.num_seeds = num_seeds
        self.log_std_bound = log_std_bound
        self.net = EnsembleMLP(num_seeds, [obs_dim, *hidden, 2 * action_dim], generators, init)
        self.noise: list[torch.Generator] | None = None

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`(mu, log_std)` of the pre-tanh Gaussians at `obs [K, M, D]`, each `[K, M, A]`, log-std bounded.

        In the weights' precision whatever the autocast: the matmuls may run in bfloat16,
        the distribution does not.
        """
        mu, log_std = self.net(obs).chunk(2, dim=-1)
        if self.log_std_bound == "tanh":  # Smooth: the gradient never vanishes at the bound.
            half = 0.5 * (LOG_STD_MAX - TANH_LOG_STD_MIN)
            return mu, TANH_LOG_STD_MIN + half * (torch.tanh(log_std) + 1.0)
        return mu, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)  # The authors': zero gradient outside.

    def standard_normal(self, shape: Sequence[int], like: torch.Tensor) -> torch.Tensor:
        """Standard normal noise `[K, ...]`, seed k's from its own generator."""
        return seeded_normal(shape, self.noise, like)

    def forward(self, obs: torch.Tensor, num_samples: int = 1, with_log_prob: bool = True) -> PolicyOutput:
        """Reparameterised samples `a = tanh(mu + sigma * eps)` at `obs [K, M, D]`, with their log-densities.

        `with_log_prob=False` skips the log-densities (`log_prob` is None): a loss that
        does not use them saves their ops on the hot path.
        """
        mu, log_std = self.distribution(obs)
        k, m, a = mu.shape
        eps = self.standard_normal((k, num_samples, m, a), mu)
        u = mu.unsqueeze(1) + log_std.exp().unsqueeze(1) * eps
        log_prob = None
        if with_log_prob:
            # log N(u; mu, sigma) - sum log(1 - tanh(u)^2), the latter in its stable form.
            log_prob = (-0.5 * eps.square() - log_std.unsqueeze(1) - _HALF_LOG_2PI).sum(-1) - tanh_log_det(u)
        return PolicyOutput(torch.tanh(u), log_prob, log_std, mu, u)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool) -> torch.Tensor:
        """One action per seed for `obs [K, D]`, `[K, A]`: `tanh(mu)` when deterministic, else a sample."""
        mu, log_std = self.distribution(obs.unsqueeze(1))
        if deterministic:
            return torch.tanh(mu[:, 0])
        return torch.tanh(mu + log_std.exp() * self.standard_normal(mu.shape, mu))[:, 0]


def seeded_normal(shape: Sequence[int], generators: Sequence[torch.Generator] | None, like: torch.Tensor):
    """Standard normal noise `[K, ...]` like `like`, seed k's from `generators[k]` (torch's global RNG if None)."""
    if generators is None:
        return torch.randn(shape, dtype=like.dtype, device=like.device)
    if isinstance(generators, SeedNoise):  # The learner's: it may be replaying a compiled update's draws.
        return generators.normal(shape, like)
    return draw_normal(generators, shape, like.dtype, like.device)


class DeterministicPolicy(nn.Module):
    """K deterministic policies `tanh(f(s))` in [-1, 1]; acting adds Gaussian exploration noise (TD3).

    The noise of seed k comes from `noise[k]` (the learner's generators) when set.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden: tuple[int, ...] = (256, 256),
        exploration_noise: float = 0.1,
        num_seeds: int = 1,
        generators: Sequence[torch.Generator] | None = None,
        init: str = "xavier",
    ):
        super().__init__()
        self.net = EnsembleMLP(num_seeds, [obs_dim, *hidden, action_dim], generators, init)
        self.num_seeds = num_seeds
        self.exploration_noise = exploration_noise
        self.noise: list[torch.Generator] | None = None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Actions `[K, M, A]` at `obs [K, M, D]`, in the weights' precision."""
        return torch.tanh(self.net(obs))

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool) -> torch.Tensor:
        """One action per seed for `obs [K, D]`, `[K, A]`: `tanh(f(s))`, plus clipped noise unless deterministic."""
        action = self(obs.unsqueeze(1))[:, 0]
        if deterministic or self.exploration_noise == 0:
            return action
        return (action + self.exploration_noise * seeded_normal(action.shape, self.noise, action)).clamp(-1.0, 1.0)


def seed_slice(state: dict[str, Any], index: int) -> dict[str, Any]:
    """Seed `index`'s part of a K-seed network's `state_dict`: every tensor's leading axis is the seed."""
    return {name: value[index : index + 1] for name, value in state.items()}


class EnsembleCritic(nn.Module):
    """J Q-functions `Q_j(s, a)` per seed (J = 2: the twin critics), K x J members evaluated together as
    batched matmuls; member j of seed k is initialised from seed k's generator."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden: tuple[int, ...] = (256, 256),
        num_critics: int = 2,
        num_seeds: int = 1,
        generators: Sequence[torch.Generator] | None = None,
        init: str = "xavier",
    ):
        super().__init__()
        self.num_critics = num_critics
        self.num_seeds = num_seeds
        self.net = EnsembleMLP(num_seeds * num_critics, [obs_dim + action_dim, *hidden, 1], generators, init)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q-values `[K, J, *batch]` for `obs [K, *batch, D]`, `action [K, *batch, A]`."""
        k, *batch_shape, _ = obs.shape
        x = torch.cat([obs, action], dim=-1).reshape(k, 1, -1, obs.shape[-1] + action.shape[-1])
        # [K, J, M, D+A] as [K*J, M, D+A]: a view for K = 1 (the J copies share memory), one copy else.
        x = x.expand(k, self.num_critics, -1, -1).flatten(0, 1)
        q = self.net(x)
        return q.reshape(k, self.num_critics, *batch_shape)
