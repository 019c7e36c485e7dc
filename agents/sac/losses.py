"""SAC's critic target and actor objective (Haarnoja et al. 2018, v2), shaped as `agents/sspg/losses.py`.

Shapes: `B` transitions, `N` policy samples per state (1 here), `J = 2` critics.
"""

from __future__ import annotations

import torch


def critic_target(reward, discount, next_q, next_log_prob, *, alpha, gamma) -> torch.Tensor:
    """`r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`, `[B]`, without gradient."""
    with torch.no_grad():
        next_v = (next_q.min(0).values - alpha * next_log_prob).mean(0)
        return reward + gamma * discount * next_v


def critic_loss(q: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Both critics' mean squared errors against `y`, summed."""
    return (q - y).square().mean(-1).sum()


def actor_loss(q: torch.Tensor, log_prob: torch.Tensor, *, alpha) -> torch.Tensor:
    """`E[alpha log pi(a|s) - min_j Q_j(s, a)]` with `a` reparameterised, a scalar."""
    return (alpha * log_prob - q).mean()
