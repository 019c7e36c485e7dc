"""The feed-forward actor: the policy's sample while training, `tanh(mu)` for evaluation."""

from __future__ import annotations

from collections.abc import Sequence

import dm_env
import numpy as np
import torch

from agents.core import Actor, Adder, Policy


class FeedForwardActor(Actor):
    """Acts for every seed of a group with a policy it shares with the learner (`update()` has nothing to pull).

    Args:
      policy: the learner's policy network of K seeds (anything with `act(obs, deterministic)`).
      adders: one per seed, where its experience goes; None for an evaluation actor.
      deterministic: act with the mean action `tanh(mu)` instead of a sample.
      seed_index: act for this one seed of the policy's K (observations `[1, D]`), e.g. to
        record one seed's video; None acts for all K.
    """

    def __init__(
        self,
        policy: Policy,
        adders: Sequence[Adder] | None = None,
        *,
        deterministic: bool = False,
        seed_index: int | None = None,
    ):
        self._policy = policy
        self._adders = adders
        self.deterministic = deterministic
        self._seed_index = seed_index
        self._device = next(policy.parameters()).device

    @property
    def policy(self) -> Policy:
        """The policy it acts with (K seeds; one for an evaluation actor)."""
        return self._policy

    def select_action(self, observations: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            obs = torch.from_numpy(np.asarray(observations, np.float32)).to(self._device)
            if self._seed_index is None:
                return self._policy.act(obs, self.deterministic).cpu().numpy()
            k = self._seed_index
            full = torch.zeros((self._policy.num_seeds, obs.shape[-1]), dtype=obs.dtype, device=obs.device)
            full[k] = obs[0]
            return self._policy.act(full, self.deterministic)[k : k + 1].cpu().numpy()

    def observe_first(self, timestep: dm_env.TimeStep, seed: int = 0) -> None:
        if self._adders is not None:
            self._adders[seed].add_first(timestep)

    def observe(self, actions: np.ndarray, next_timesteps: Sequence[dm_env.TimeStep]) -> None:
        if self._adders is not None:
            for adder, action, timestep in zip(self._adders, actions, next_timesteps):
                adder.add(action, timestep)
