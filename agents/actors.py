"""The feed-forward actor: the policy's sample while training, `tanh(mu)` for evaluation."""

from __future__ import annotations

import dm_env
import numpy as np
import torch

from agents.core import Actor, Adder, Policy


class FeedForwardActor(Actor):
    """Acts with a policy it shares with the learner (so `update()` has nothing to pull).

    Args:
      policy: the learner's policy network (anything with `act(obs, deterministic)`).
      adder: where experience goes; None for an evaluation actor.
      deterministic: act with the mean action `tanh(mu)` instead of a sample.
    """

    def __init__(self, policy: Policy, adder: Adder | None = None, *, deterministic: bool = False):
        self._policy = policy
        self._adder = adder
        self.deterministic = deterministic
        self._device = next(policy.parameters()).device

    def select_action(self, observation: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            obs = torch.from_numpy(observation).to(self._device)
            return self._policy.act(obs, self.deterministic).cpu().numpy()

    def observe_first(self, timestep: dm_env.TimeStep) -> None:
        if self._adder is not None:
            self._adder.add_first(timestep)

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        if self._adder is not None:
            self._adder.add(action, next_timestep)
