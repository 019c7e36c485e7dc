"""SSPG's config: every field of the agent, its default and its equation, in one place."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from agents.config import MaxEntropyConfig, check, check_choice


@dataclasses.dataclass(frozen=True)
class SSPGConfig(MaxEntropyConfig):
    """SSPG's hyperparameters; the shared ones are `MaxEntropyConfig`'s.

    Attributes:
      num_action_samples: N of eq. 13-15, policy samples per state (authors' code: 1).
      entropy_in_critic_target: eq. 15 (True, authors' code) or eq. 16/17 (False).
      actor_gradient: how the actor's Q term is differentiated (`agents/sspg/losses.py`):
        "reparameterized", eq. 14 through `a = tanh(mu + sigma eps)`; "authors_code", the
        authors' `-log pi(a|s) * Q(s, a).detach()` with `a` from rsample and their
        `log(1 - tanh^2 + 1e-6)`; "likelihood_ratio", a score-function estimator
        `-log pi(a_i|s) (Q(s, a_i) - mean_k Q(s, a_k))` of detached samples (N >= 2).
      entropy_estimator: "sample", `-mean_i log pi(a_i|s')`, the entropy of the tanh policy
        that acts, as eq. 7 defines it; or "gaussian", section 6.1's closed form for the
        pre-tanh Gaussian (authors' code). The closed form is unbounded in sigma while the
        squashed policy's entropy is not, so `alpha * H(s')` drives log-std to its bound
        (RESULTS.md); hence the default.
      mask_entropy_at_termination: drop `alpha H(s')` at terminal `s'` (authors': False).
      alpha, tune_alpha: learned by default, from 1.0 toward `target_entropy` (-|A|) as our
        SAC, on the entropy that shapes the reward, `H(.|s')` as `entropy_estimator` computes
        it (ours: the authors fix alpha at 0.2, 0.1 for Humanoid, a temperature made for Gym's
        reward scale, under which SSPG stayed near-uniform on half of DMC-100k; RESULTS.md).
        `:paper` and `:official` pin the authors' fixed alpha.
    """

    alpha: float = 1.0
    tune_alpha: bool = True

    num_action_samples: int = 1
    entropy_in_critic_target: bool = True
    actor_gradient: str = "reparameterized"
    entropy_estimator: str = "sample"
    mask_entropy_at_termination: bool = False

    LEARNER: ClassVar[str] = "agents.sspg.learner:SSPGLearner"
    ACTOR_GRADIENTS: ClassVar[tuple[str, ...]] = ("reparameterized", "authors_code", "likelihood_ratio")
    ENTROPY_ESTIMATORS: ClassVar[tuple[str, ...]] = ("sample", "gaussian")

    def validate(self) -> None:
        super().validate()
        n = self.num_action_samples
        check(n >= 1, "num_action_samples", ">= 1", n)
        check_choice("actor_gradient", self.actor_gradient, self.ACTOR_GRADIENTS)
        check_choice("entropy_estimator", self.entropy_estimator, self.ENTROPY_ESTIMATORS)
        if self.actor_gradient == "likelihood_ratio":
            check(n >= 2, "num_action_samples", ">= 2 with actor_gradient='likelihood_ratio' (its baseline)", n)
