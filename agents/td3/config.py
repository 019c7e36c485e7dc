"""TD3's config: the off-policy fields, and its own four; defaults are Fujimoto et al.'s (their repository's
main.py and TD3.py), but for one labelled departure, with their setting one preset away (`td3-fujimoto`)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from agents.config import OffPolicyConfig, check, finite


@dataclasses.dataclass(frozen=True)
class TD3Config(OffPolicyConfig):
    """TD3's hyperparameters; the shared ones are `OffPolicyConfig`'s (lr 3e-4, batch 256, tau 0.005 as theirs).

    Attributes:
      exploration_noise: std of the Gaussian noise added to the policy's action when acting
        (in [-1, 1] action units). Departs from theirs (0.1): with 0.1 TD3 missed the
        cartpole-swingup bar (6 seeds, 618 +- 100 against 700 by 50k steps), with 0.2 it met
        both bars (RESULTS.md, "TD3"). `configs/<task>.py:td3-fujimoto` runs theirs.
      policy_noise: std of the target policy smoothing noise (theirs: 0.2).
      noise_clip: the smoothing noise is clipped to [-noise_clip, noise_clip] (theirs: 0.5).
      policy_delay: the actor and the targets are updated every this many critic updates (theirs: 2).
    """

    exploration_noise: float = 0.2
    policy_noise: float = 0.2
    noise_clip: float = 0.5
    policy_delay: int = 2

    LEARNER: ClassVar[str] = "agents.td3.learner:TD3Learner"
    PRESETS: ClassVar[dict[str, dict]] = {"td3-fujimoto": {"exploration_noise": 0.1}}  # sfujim/TD3 main.py

    def validate(self) -> None:
        super().validate()
        for name in ("exploration_noise", "policy_noise", "noise_clip"):
            value = getattr(self, name)
            check(finite(value) and value >= 0, name, "a finite number >= 0", value)
        check(self.policy_delay >= 1, "policy_delay", ">= 1", self.policy_delay)
