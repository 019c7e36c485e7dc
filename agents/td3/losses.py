"""TD3's math (Fujimoto et al. 2018, Algorithm 1): the smoothed target action, the clipped double-Q target, the actor.

Shapes: `K` seeds (each loss is per seed), `B` transitions, `J = 2` critics, `A` action
dimensions; axes are counted from the right, so the seed axis may be absent.
"""

from __future__ import annotations

import torch


def smoothed_target_action(
    target_action: torch.Tensor, eps: torch.Tensor, *, policy_noise: float, noise_clip: float
) -> torch.Tensor:
    """`a' = clip(pi'(s') + clip(sigma eps, -c, c), -1, 1)`: target policy smoothing (eq. 14 of the paper).

    `target_action [K, B, A]` is the target policy's `pi'(s')`, `eps` standard normal noise of its shape.
    """
    noise = (policy_noise * eps).clamp(-noise_clip, noise_clip)
    return (target_action + noise).clamp(-1.0, 1.0)


def critic_target(reward: torch.Tensor, discount: torch.Tensor, next_q: torch.Tensor, *, gamma: float) -> torch.Tensor:
    """`y = r + gamma d min_j Qbar_j(s', a')`, `[K, B]`, without gradient (clipped double Q-learning).

    `next_q [K, J, B]`: the target critics at the smoothed target action; `d` is 0 at a termination.
    """
    with torch.no_grad():
        return reward + gamma * discount * next_q.min(-2).values


def critic_loss(q: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Both critics' mean squared errors against `y`, summed (theirs: `mse(Q1, y) + mse(Q2, y)`), each seed's `[K]`."""
    return (q - y.unsqueeze(-2)).square().mean(-1).sum(-1)


def actor_loss(q1: torch.Tensor) -> torch.Tensor:
    """`-mean_B Q_1(s, pi(s))`, each seed's `[K]`: the deterministic policy gradient through the first critic."""
    return -q1.mean(-1)
