"""Networks shared by SSPG and SAC: a tanh-squashed Gaussian policy and twin critics.

The twin critics are one module whose weights carry a leading ensemble axis of 2,
so both Q-functions run as one batched matmul per layer instead of two modules.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # The clamp of the authors' code (and pytorch-soft-actor-critic).
TANH_LOG_STD_MIN = -5.0  # The tanh bound's floor, as pytorch_sac's [-5, 2]: log-std starts near -1.5.
_HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
_LOG2 = math.log(2.0)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    """`H = 0.5 * sum log(2 pi e sigma^2)` of a diagonal Gaussian (paper section 6.1).

    Differentiable in `log_std`; the last axis is summed.
    """
    return log_std.sum(-1) + log_std.shape[-1] * (0.5 + _HALF_LOG_2PI)


def _init(module: nn.Module) -> None:
    # Xavier-uniform weights and zero biases, as the authors' code.
    if isinstance(module, nn.Linear):
        nn.init.xavier_uniform_(module.weight)
        nn.init.zeros_(module.bias)


def mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU(inplace=True))  # In place: saves an allocation per layer.
    net = nn.Sequential(*layers)
    net.apply(_init)
    return net


class PolicyOutput(NamedTuple):
    """Samples of the policy at a batch of states.

    Attributes:
      action: `tanh(u)`, shape `[num_samples, batch, action_dim]`.
      log_prob: log density of `action` under the squashed distribution, `[num_samples, batch]`
        (None when not asked for).
      log_std: the pre-tanh Gaussian's log-std, bounded, `[batch, action_dim]` (for its
        closed-form entropy, `gaussian_entropy(log_std)`).
      mean: the pre-tanh Gaussian's mean `mu`, `[batch, action_dim]`.
      pre_tanh: the reparameterised sample `u = mu + sigma eps`, `[num_samples, batch, action_dim]`.
    """

    action: torch.Tensor
    log_prob: torch.Tensor | None
    log_std: torch.Tensor
    mean: torch.Tensor
    pre_tanh: torch.Tensor


def gaussian_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """`sum log N(u; mu, sigma)` over the last axis."""
    return (-0.5 * ((u - mean) / log_std.exp()).square() - log_std - _HALF_LOG_2PI).sum(-1)


def tanh_log_det(u: torch.Tensor) -> torch.Tensor:
    """`sum log(1 - tanh(u)^2)` over the last axis, in its exact, stable form."""
    return (2.0 * (_LOG2 - u - F.softplus(-2.0 * u))).sum(-1)


class TanhGaussianPolicy(nn.Module):
    """A Gaussian with state-dependent mean and log-std, squashed by tanh into [-1, 1]."""

    def __init__(
        self, obs_dim: int, action_dim: int, hidden: tuple[int, ...] = (256, 256), log_std_bound: str = "clamp"
    ):
        super().__init__()
        if log_std_bound not in ("clamp", "tanh"):
            raise ValueError(f"log_std_bound must be 'clamp' or 'tanh', got {log_std_bound!r}.")
        self.action_dim = action_dim
        self.log_std_bound = log_std_bound
        self.net = mlp([obs_dim, *hidden, 2 * action_dim])

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """`(mu, log_std)` of the pre-tanh Gaussian, log-std bounded above by LOG_STD_MAX."""
        mu, log_std = self.net(obs).chunk(2, dim=-1)
        if self.log_std_bound == "tanh":  # Smooth: the gradient never vanishes at the bound.
            half = 0.5 * (LOG_STD_MAX - TANH_LOG_STD_MIN)
            return mu, TANH_LOG_STD_MIN + half * (torch.tanh(log_std) + 1.0)
        return mu, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)  # The authors': zero gradient outside.

    def forward(self, obs: torch.Tensor, num_samples: int = 1, with_log_prob: bool = True) -> PolicyOutput:
        """Reparameterised samples `a = tanh(mu + sigma * eps)` with their log-densities.

        `with_log_prob=False` skips the log-densities (`log_prob` is None): a loss that
        does not use them saves their ops on the hot path.
        """
        mu, log_std = self.distribution(obs)
        eps = torch.randn((num_samples, *mu.shape), dtype=mu.dtype, device=mu.device)
        u = mu + log_std.exp() * eps
        log_prob = None
        if with_log_prob:
            # log N(u; mu, sigma) - sum log(1 - tanh(u)^2), the latter in its stable form.
            log_prob = (-0.5 * eps.square() - log_std - _HALF_LOG_2PI).sum(-1) - tanh_log_det(u)
        return PolicyOutput(torch.tanh(u), log_prob, log_std, mu, u)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool) -> torch.Tensor:
        """One action per state: `tanh(mu)` when deterministic, else a sample."""
        mu, log_std = self.distribution(obs)
        if deterministic:
            return torch.tanh(mu)
        return torch.tanh(mu + log_std.exp() * torch.randn_like(mu))


class TwinCritic(nn.Module):
    """Two Q-functions `Q_j(s, a)`, j = 1, 2, evaluated together as batched matmuls."""

    def __init__(self, obs_dim: int, action_dim: int, hidden: tuple[int, ...] = (256, 256), num_critics: int = 2):
        super().__init__()
        sizes = [obs_dim + action_dim, *hidden, 1]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            weight = torch.empty(num_critics, fan_in, fan_out)
            for w in weight:  # Xavier-uniform per critic, as for nn.Linear above.
                nn.init.xavier_uniform_(w.T)
            self.weights.append(nn.Parameter(weight))
            self.biases.append(nn.Parameter(torch.zeros(num_critics, 1, fan_out)))
        self.num_critics = num_critics
        # (weight, bias) per layer, read once: indexing a ParameterList costs more than the ops.
        self._layers = tuple(zip(self.weights, self.biases))

    def _apply(self, fn, recurse=True):
        module = super()._apply(fn, recurse)
        self._layers = tuple(zip(self.weights, self.biases))  # In case `.to()` made new Parameters.
        return module

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Q-values of shape `[num_critics, *batch]` for `obs [*batch, D]`, `action [*batch, A]`."""
        batch_shape = obs.shape[:-1]
        x = torch.cat([obs, action], dim=-1).reshape(1, -1, obs.shape[-1] + action.shape[-1])
        x = x.expand(self.num_critics, -1, -1)
        *hidden, (w_out, b_out) = self._layers
        for w, b in hidden:
            x = F.relu(torch.baddbmm(b, x, w), inplace=True)
        # One output unit: a dot product. On the CPU it costs about half of a one-column
        # bmm forward and backward (whose backward copies operands for a rank-1 product).
        q = (x * w_out.mT).sum(-1) + b_out[..., 0]
        return q.reshape(self.num_critics, *batch_shape)
