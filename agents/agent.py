"""An agent that interleaves acting and learning (after Acme's `agent.Agent`).

Uniform random actions for the first `start_steps` environment steps, the policy
after; one learner step per `1 / updates_per_step` environment steps (fractional
rates accumulate), once replay holds `max(batch_size, min_replay)` transitions.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np

from agents.actors import FeedForwardActor
from agents.core import Actor, Learner
from agents.replay import ReplayBuffer


class Agent(Actor):
    """Acts, writes experience to replay, and learns from it as it goes."""

    def __init__(
        self,
        actor: FeedForwardActor,
        learner: Learner,
        replay: ReplayBuffer,
        *,
        action_shape: tuple[int, ...],
        start_steps: int = 10_000,
        min_replay: int = 256,
        batch_size: int = 256,
        updates_per_step: float = 1.0,
        seed: int = 0,
    ):
        if updates_per_step <= 0:
            raise ValueError(f"updates_per_step must be > 0, got {updates_per_step}.")
        self.actor = actor
        self.learner = learner
        self.replay = replay
        self._action_shape = tuple(action_shape)
        self._start_steps = start_steps
        self._min_replay = max(batch_size, min_replay)
        self._updates_per_step = updates_per_step
        self._rng = np.random.default_rng(seed)
        self.num_steps = 0  # Environment steps observed.
        self._update_credit = 0.0
        self.metrics: dict[str, Any] = {}

    def select_action(self, observation: np.ndarray) -> np.ndarray:
        if self.num_steps < self._start_steps:
            return self._rng.uniform(-1.0, 1.0, self._action_shape).astype(np.float32)
        return self.actor.select_action(observation)

    def observe_first(self, timestep: dm_env.TimeStep) -> None:
        self.actor.observe_first(timestep)

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        self.actor.observe(action, next_timestep)
        self.num_steps += 1

    def update(self) -> None:
        if len(self.replay) < self._min_replay:
            return
        self._update_credit += self._updates_per_step
        while self._update_credit >= 1.0:
            self.metrics = self.learner.step()
            self._update_credit -= 1.0
        self.actor.update()

    def evaluation_actor(self) -> FeedForwardActor:
        """An actor with the mean action `tanh(mu)` of the policy being trained (it follows the learner)."""
        return FeedForwardActor(self.learner.policy, deterministic=True)

    @staticmethod
    def learner_state(state: dict[str, Any]) -> dict[str, Any]:
        """The learner's part of what `state_dict` returned."""
        return state["learner"]

    def state_dict(self) -> dict[str, Any]:
        return {
            "learner": self.learner.state_dict(),
            "replay": self.replay.state_dict(),
            "num_steps": self.num_steps,
            "update_credit": self._update_credit,
            "rng": self._rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state["learner"])
        self.replay.load_state_dict(state["replay"])
        self.num_steps = int(state["num_steps"])
        self._update_credit = float(state["update_credit"])
        self._rng.bit_generator.state = state["rng"]
