"""SSPG's math, equation by equation (paper section 5): H(s'), the critic target, the actor loss.

Shapes: `K` seeds (a leading axis every tensor has, trained independently: each loss is
per seed), `B` transitions, `N` policy samples per state, `J` critics (2 by default). Every function
also takes its inputs without the seed axis (axes are counted from the right).

Switches (each one config field away, see `agents/sspg/config.py:SSPGConfig`):
  entropy_estimator: which `H(.|s')` shapes the reward of eq. 7 (`next_state_entropy`).
  entropy_in_critic_target: eq. 15 (True, the default and the authors' code) puts the
    shaped reward's `alpha * H(s')` into the critic target; eq. 16 (False) leaves it
    out and the entropy enters only on the actor side (eq. 17, Algorithm 1 lines 21-22).
  actor_gradient: how the `Q` term of eq. 14 is differentiated (`actor_q_term`).
  mask_entropy_at_termination: drop `alpha * H(s')` where `s'` is terminal (the
    authors' code and eq. 7 keep it).

With `n_step > 1` (not in the paper) `r` is the n-step return of the environment
reward and `s'` the bootstrap state: the entropies of the intermediate states,
which depend on the current policy, are not in the target.
"""

from __future__ import annotations

import torch

from agents.networks import PolicyOutput, gaussian_entropy, gaussian_log_prob

AUTHORS_TANH_EPSILON = 1e-6  # The authors' model.py: log(1 - tanh(u)^2 + 1e-6).


def next_state_entropy(next_pi: PolicyOutput, estimator: str) -> torch.Tensor:
    """`H(.|s')` of eq. 7, `[K, B]`, with gradient to the policy.

    Args:
      next_pi: the policy's samples at the next states (`log_prob` needed for "sample").
      estimator: "sample", `-(1/N) sum_i log pi(a_i|s')`, the entropy of the tanh policy
        that acts; "gaussian", `0.5 sum log(2 pi e sigma^2)`, section 6.1's closed form for
        the pre-tanh Gaussian (the authors' code).
    """
    if estimator == "gaussian":
        return gaussian_entropy(next_pi.log_std)
    if estimator == "sample":
        return -next_pi.log_prob.mean(-2)
    raise ValueError(f"entropy_estimator must be 'sample' or 'gaussian', got {estimator!r}.")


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
      reward: `r(s, a)`, `[K, B]`.
      discount: `d`, 0 at a termination, 1 otherwise (n-step: see the adder), `[K, B]`.
      next_q: target critics at `(s', a'_i)` with `a'_i ~ pi(.|s')`, `[K, J, N, B]`.
      next_entropy: `H(.|s')`, `[K, B]`.
      alpha: the temperature, `[K, 1]` (each seed's) or a number.
      gamma: the discount factor.
      entropy_in_critic_target: eq. 15 when True, eq. 16 when False.
      entropy_mask: multiplies `H(s')`; 0 at terminal `s'` to mask it.

    Returns:
      `y = r + alpha H(s') + gamma d (1/N) sum_i min_j Qbar_j(s', a'_i)`, `[K, B]`.
    """
    with torch.no_grad():
        next_v = next_q.min(-3).values.mean(-2)  # eq. 13: V(s') as the mean over the N samples.
        y = reward + gamma * discount * next_v
        if entropy_in_critic_target:
            y = y + alpha * entropy_mask * next_entropy  # r^pi of eq. 7 inside eq. 15.
    return y


def critic_loss(q: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Both critics' mean squared errors against `y`, summed as the authors' code (eq. 15 without its 1/2).

    `q [K, J, B]`, `y [K, B]`; returns each seed's loss, `[K]`.
    """
    return (q - y.unsqueeze(-2)).square().mean(-1).sum(-1)


def authors_log_prob(pi: PolicyOutput) -> torch.Tensor:
    """`log pi(a|s)` as the authors' code computes it, `[K, N, B]`, with gradient through `u` and the policy.

    `log N(u; mu, sigma) - sum log(1 - tanh(u)^2 + 1e-6)` with `u` from rsample. The
    epsilon bounds the tanh term: without it, its gradient in `u` is `2 tanh(u)` for ever.
    """
    squash = torch.log(1.0 - torch.tanh(pi.pre_tanh).square() + AUTHORS_TANH_EPSILON).sum(-1)
    return gaussian_log_prob(pi.pre_tanh, pi.mean.unsqueeze(-3), pi.log_std.unsqueeze(-3)) - squash


def actor_q_term(q: torch.Tensor, pi: PolicyOutput, actor_gradient: str) -> torch.Tensor:
    """The surrogate whose gradient is the actor's `Q` gradient, `[K, B]` (to be maximised).

    Args:
      q: `min_j Q_j(s, a_i(theta))` with gradient to the actions, `[K, N, B]`.
      pi: the policy's samples at the states `s` of the batch.
      actor_gradient:
        "reparameterized": `(1/N) sum_i Q(s, a_i)`, eq. 14 through `a_i = tanh(mu + sigma eps_i)`.
        "authors_code": `(1/N) sum_i log pi(a_i|s) * Q(s, a_i).detach()` with the authors'
          log-density (`authors_log_prob`): their sspg.py's policy loss, as they wrote it.
        "likelihood_ratio": the score-function estimator of grad E_pi[Q(s, a)],
          `(1/N) sum_i log pi(a_i|s) (Q(s, a_i) - b(s))` with the samples detached and the
          baseline `b(s) = (1/N) sum_k Q(s, a_k)` (needs N >= 2). With `u` detached the
          tanh Jacobian carries no gradient, so this is `log N(u_i; mu, sigma)` times the advantage.
    """
    if actor_gradient == "reparameterized":
        return q.mean(-2)
    if actor_gradient == "authors_code":
        return (authors_log_prob(pi) * q.detach()).mean(-2)
    if actor_gradient == "likelihood_ratio":
        advantage = (q - q.mean(-2, keepdim=True)).detach()
        log_n = gaussian_log_prob(pi.pre_tanh.detach(), pi.mean.unsqueeze(-3), pi.log_std.unsqueeze(-3))
        return (log_n * advantage).mean(-2)
    raise ValueError(
        f"actor_gradient must be 'reparameterized', 'authors_code' or 'likelihood_ratio', got {actor_gradient!r}."
    )


def actor_loss(
    q_term: torch.Tensor,
    next_entropy: torch.Tensor,
    *,
    alpha: torch.Tensor | float,
    entropy_mask: torch.Tensor | float = 1.0,
) -> torch.Tensor:
    """Minus the actor objective: eq. 14 plus the `alpha * grad H(s')` term of Theorem 4.1.

    Args:
      q_term: `actor_q_term(...)`, `[K, B]`.
      next_entropy: `H(.|s')` with gradient to the policy, `[K, B]`.
      alpha: the temperature, `[K, 1]` or a number.
      entropy_mask: multiplies `H(s')`; 0 at terminal `s'` to mask it.

    Returns:
      `-mean_B[q_term + alpha H(s')]`, each seed's, `[K]`.
    """
    return -(q_term + alpha * entropy_mask * next_entropy).mean(-1)
