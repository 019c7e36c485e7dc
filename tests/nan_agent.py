"""An SSPG learner made to produce NaN at a known update, for the finiteness guard's tests."""

import dataclasses
from typing import ClassVar

import torch

from agents.sspg.config import SSPGConfig
from agents.sspg.learner import SSPGLearner


@dataclasses.dataclass(frozen=True)
class NaNAtUpdateConfig(SSPGConfig):
    """SSPG whose update number `nan_at_update` (1-based) turns the policy's weights and the losses to NaN."""

    nan_at_update: int = 100

    LEARNER: ClassVar[str] = "tests.nan_agent:NaNAtUpdateLearner"


class NaNAtUpdateLearner(SSPGLearner):
    def update(self, batch):
        metrics = super().update(batch)
        if self.num_updates + 1 == self.config.nan_at_update:
            with torch.no_grad():
                for p in self.policy.parameters():
                    p.fill_(float("nan"))
            metrics = {**metrics, "critic_loss": torch.tensor(float("nan"))}
        return metrics
