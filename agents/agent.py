"""An agent that interleaves acting and learning (after Acme's `agent.Agent`), for a group of K seeds.

Uniform random actions for the first `start_steps` environment steps, the policy
after; one learner step per `1 / updates_per_step` environment steps (fractional
rates accumulate), once every seed's replay lane holds `max(batch_size, min_replay)`
transitions. The K environments step in lockstep, so every seed has taken the same
number of steps and one learner step updates all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import dm_env
import numpy as np

from agents.actors import FeedForwardActor
from agents.adders import NStepTransitionAdder
from agents.core import Actor, Learner
from agents.replay import ReplayBuffer

ACTION_STREAM = 2  # Seed s draws its warm-up actions from `default_rng([s, ACTION_STREAM])`.


class Agent(Actor):
    """Acts, writes experience to replay, and learns from it as it goes."""

    def __init__(
        self,
        actor: FeedForwardActor,
        learner: Learner,
        replay: ReplayBuffer,
        adders: Sequence[NStepTransitionAdder],
        *,
        action_shape: tuple[int, ...],
        seeds: Sequence[int] = (0,),
        start_steps: int = 10_000,
        min_replay: int = 256,
        batch_size: int = 256,
        updates_per_step: float = 1.0,
    ):
        if updates_per_step <= 0:
            raise ValueError(f"updates_per_step must be > 0, got {updates_per_step}.")
        self.actor = actor
        self.learner = learner
        self.replay = replay
        self.adders = list(adders)
        self.seeds = tuple(int(s) for s in seeds)
        self._action_shape = tuple(action_shape)
        self._start_steps = start_steps
        self._min_replay = max(batch_size, min_replay)
        self._updates_per_step = updates_per_step
        self._rngs = [np.random.default_rng([seed, ACTION_STREAM]) for seed in self.seeds]
        self.num_steps = 0  # Environment steps observed, per seed.
        self._update_credit = 0.0
        self.metrics: dict[str, Any] = {}  # The latest update's, each a `[K]` tensor.

    @property
    def num_seeds(self) -> int:
        return len(self.seeds)

    def select_action(self, observations: np.ndarray) -> np.ndarray:
        if self.num_steps < self._start_steps:
            return np.stack([rng.uniform(-1.0, 1.0, self._action_shape).astype(np.float32) for rng in self._rngs])
        return self.actor.select_action(observations)

    def observe_first(self, timestep: dm_env.TimeStep, seed: int = 0) -> None:
        self.actor.observe_first(timestep, seed)

    def observe(self, actions: np.ndarray, next_timesteps: Sequence[dm_env.TimeStep]) -> None:
        self.actor.observe(actions, next_timesteps)
        self.num_steps += 1

    def update(self) -> None:
        if len(self.replay) < self._min_replay:
            return
        self._update_credit += self._updates_per_step
        while self._update_credit >= 1.0:
            self.metrics = self.learner.step()
            self._update_credit -= 1.0
        self.actor.update()

    def evaluation_actor(self, seed_index: int | None = None) -> FeedForwardActor:
        """An actor with the mean action `tanh(mu)` of the policy being trained (it follows the learner).

        `seed_index` makes it act for that one seed (observations `[1, D]`).
        """
        return FeedForwardActor(self.learner.policy, deterministic=True, seed_index=seed_index)

    @staticmethod
    def learner_state(state: dict[str, Any]) -> dict[str, Any]:
        """The learner's part of what `state_dict` returned."""
        return state["learner"]

    def state_dict(self) -> dict[str, Any]:
        return {
            "learner": self.learner.state_dict(),
            "replay": self.replay.state_dict(),
            "adders": [adder.state_dict() for adder in self.adders],
            "num_steps": self.num_steps,
            "update_credit": self._update_credit,
            "rng": [rng.bit_generator.state for rng in self._rngs],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state["learner"])
        self.replay.load_state_dict(state["replay"])
        for adder, adder_state in zip(self.adders, state["adders"]):
            adder.load_state_dict(adder_state)
        self.num_steps = int(state["num_steps"])
        self._update_credit = float(state["update_credit"])
        for rng, rng_state in zip(self._rngs, state["rng"]):
            rng.bit_generator.state = rng_state
