"""SSPG's critic target and actor objective, equation by equation (paper section 5).

Shapes: `B` transitions, `N` policy samples per state, `J = 2` critics.

Switches (each one config field away, see `SSPGConfig`):
  entropy_in_critic_target: eq. 15 (True, the default and the authors' code) puts the
    shaped reward's `alpha * H(s')` into the critic target; eq. 16 (False) leaves it
    out and the entropy enters only on the actor side (eq. 17, Algorithm 1 lines 21-22).
  actor_gradient: "reparameterized" maximises eq. 14 through `a_i = tanh(mu + sigma eps_i)`;
    "likelihood_ratio" is the authors' code's form `log pi(a|s) * Q(s, a).detach()`
    (with `a` from rsample, so not a clean score-function estimator).
  mask_entropy_at_termination: drop `alpha * H(s')` where `s'` is terminal (the
    authors' code and eq. 7 keep it).

With `n_step > 1` (not in the paper) `r` is the n-step return of the environment
reward and `s'` the bootstrap state: the entropies of the intermediate states,
which depend on the current policy, are not in the target.
"""

from __future__ import annotations

import torch


def critic_target(
    reward: torch.Tensor,
    discount: torch.Tensor,
    next_q: torch.Tensor,
    next_entropy: torch.Tensor,
    *,
    alpha: torch.Tensor | float,
    gamma: float,
    entropy_in_critic_target: bool = True,
    entropy_mask: torch.Tensor | float = 1.0,
) -> torch.Tensor:
    """The regression target of eq. 15 (or eq. 16), without gradient.

    Args:
      reward: `r(s, a)`, `[B]`.
      discount: `d`, 0 at a termination, 1 otherwise (n-step: see the adder), `[B]`.
      next_q: target critics at `(s', a'_i)` with `a'_i ~ pi(.|s')`, `[J, N, B]`.
      next_entropy: `H(.|s')`, `[B]`.
      alpha: the temperature.
      gamma: the discount factor.
      entropy_in_critic_target: eq. 15 when True, eq. 16 when False.
      entropy_mask: multiplies `H(s')`; 0 at terminal `s'` to mask it.

    Returns:
      `y = r + alpha H(s') + gamma d (1/N) sum_i min_j Qbar_j(s', a'_i)`, `[B]`.
    """
    with torch.no_grad():
        next_v = next_q.min(0).values.mean(0)  # eq. 13: V(s') as the mean over the N samples.
        y = reward + gamma * discount * next_v
        if entropy_in_critic_target:
            y = y + alpha * entropy_mask * next_entropy  # r^pi of eq. 7 inside eq. 15.
    return y


def actor_loss(
    q: torch.Tensor,
    log_prob: torch.Tensor | None,
    next_entropy: torch.Tensor,
    *,
    alpha: torch.Tensor | float,
    actor_gradient: str = "reparameterized",
    entropy_mask: torch.Tensor | float = 1.0,
) -> torch.Tensor:
    """Minus the actor objective: eq. 14 plus the `alpha * grad H(s')` term of Theorem 4.1.

    Args:
      q: `min_j Q_j(s, a_i(theta))` with gradient to the actions, `[N, B]`.
      log_prob: `log pi(a_i|s)`, `[N, B]` (used by "likelihood_ratio" only; may be None otherwise).
      next_entropy: `H(.|s')` with gradient to the policy, `[B]`.
      alpha: the temperature.
      actor_gradient: "reparameterized" or "likelihood_ratio".
      entropy_mask: multiplies `H(s')`; 0 at terminal `s'` to mask it.

    Returns:
      `-mean_B[(1/N) sum_i min_j Q_j(s, a_i) + alpha H(s')]`, a scalar.
    """
    if actor_gradient == "reparameterized":
        value = q.mean(0)  # eq. 14
    elif actor_gradient == "likelihood_ratio":
        value = (log_prob * q.detach()).mean(0)  # The authors' code: sspg.py's policy_loss.
    else:
        raise ValueError(f"actor_gradient must be 'reparameterized' or 'likelihood_ratio', got {actor_gradient!r}.")
    return -(value + alpha * entropy_mask * next_entropy).mean()
