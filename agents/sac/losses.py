"""SAC's critic target and actor objective (Haarnoja et al. 2018, v2), shaped as `agents/sspg/losses.py`.

Shapes: `K` seeds (each loss is per seed), `B` transitions, `N` policy samples per state
(1 here), `J` critics (2 by default); axes are counted from the right, so the seed axis may be absent.
"""

from __future__ import annotations

import torch


def critic_target(reward, discount, next_q, next_log_prob, *, alpha, gamma) -> torch.Tensor:
    """`r + gamma d (min_j Qbar_j(s', a') - alpha log pi(a'|s'))`, `[K, B]`, without gradient.

    `next_q [K, J, N, B]`, `next_log_prob [K, N, B]`, `alpha [K, 1]` or a number.
    """
    with torch.no_grad():
        next_v = next_q.min(-3).values.mean(-2) - alpha * next_log_prob.mean(-2)
        return reward + gamma * discount * next_v


def critic_loss(q: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Both critics' mean squared errors against `y`, summed: `q [K, J, B]`, `y [K, B]`, each seed's `[K]`."""
    return (q - y.unsqueeze(-2)).square().mean(-1).sum(-1)


def actor_loss(q: torch.Tensor, log_prob: torch.Tensor, *, alpha) -> torch.Tensor:
    """`E[alpha log pi(a|s) - min_j Q_j(s, a)]` with `a` reparameterised: `q, log_prob [K, N, B]`, each seed's `[K]`."""
    return (alpha * log_prob.mean(-2) - q.mean(-2)).mean(-1)
