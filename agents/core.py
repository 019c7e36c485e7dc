"""The interfaces the agents are built from (after Acme's `acme.core`).

An `Actor` acts in the environment and hands what it sees to an `Adder`, which
turns the stream of timesteps into transitions in replay; a `Learner` samples
replay and updates the networks the actor uses.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import Any, Protocol

import dm_env
import numpy as np


class Policy(Protocol):
    """What an actor acts with: a torch module of K seeds' members (see `agents/networks.py`).

    `OffPolicyLearner` refuses a policy without `act`, `parameters` or the right `num_seeds` when
    the agent is built (`agents.learning.check_policy`), in one line.

    Attributes:
      num_seeds: K, the members of its ensemble (an evaluation actor of one seed, and a video of
        seed k, act through all K).
      noise: one `torch.Generator` per seed, set by the learner: every random draw of seed k
        (sampling, exploration noise) comes from `noise[k]`, so seeds stay independent in a group.
    """

    num_seeds: int
    noise: list | None

    def act(self, obs, deterministic: bool):
        """One action in [-1, 1] per seed, `[K, A]`, for `obs [K, D]` (tensors): the mean action when deterministic."""

    def parameters(self):
        """The module's parameters (the actor reads their device)."""


class Actor(abc.ABC):
    """Chooses actions for K environments stepped in lockstep, one per seed, and observes them.

    A single run is a group of one (K = 1): observations are `[K, D]`, actions `[K, A]`.
    """

    @abc.abstractmethod
    def select_action(self, observations: np.ndarray) -> np.ndarray:
        """One action in [-1, 1] per seed, `[K, A]`, for one observation per seed, `[K, D]`."""

    @abc.abstractmethod
    def observe_first(self, timestep: dm_env.TimeStep, seed: int = 0) -> None:
        """Sees the FIRST timestep of an episode of seed `seed` (seeds reset on their own)."""

    @abc.abstractmethod
    def observe(self, actions: np.ndarray, next_timesteps: Sequence[dm_env.TimeStep]) -> None:
        """Sees the actions taken, `[K, A]`, and the timestep each seed's led to."""

    def update(self) -> None:  # noqa: B027 - optional hook, a no-op by default.
        """Pulls fresh weights (a no-op where actor and learner share the networks)."""


class Learner(abc.ABC):
    """Updates networks from replay."""

    @abc.abstractmethod
    def step(self) -> dict[str, Any]:
        """One gradient update; returns its metrics (tensors, read lazily)."""

    @abc.abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue learning exactly: networks, optimizers, alpha."""

    @abc.abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores what `state_dict` returned."""


class Adder(abc.ABC):
    """Writes the experience an actor sees into replay."""

    @abc.abstractmethod
    def add_first(self, timestep: dm_env.TimeStep) -> None:
        """Starts an episode at its FIRST timestep."""

    @abc.abstractmethod
    def add(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        """Adds one step; writes every transition it completes."""

    @abc.abstractmethod
    def reset(self) -> None:
        """Drops any partial episode."""
