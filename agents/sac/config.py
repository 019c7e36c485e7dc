"""SAC's config: the shared actor-critic fields, with alpha learned from 1.0 toward -|A|."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from agents.config import MaxEntropyConfig


@dataclasses.dataclass(frozen=True)
class SACConfig(MaxEntropyConfig):
    """SAC's hyperparameters (Haarnoja et al. 2018, v2): `MaxEntropyConfig`'s, alpha tuned."""

    alpha: float = 1.0
    tune_alpha: bool = True

    LEARNER: ClassVar[str] = "agents.sac.learner:SACLearner"
