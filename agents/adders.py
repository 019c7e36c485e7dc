"""The n-step transition adder: timesteps in, transitions in replay out.

For a transition starting at step t and spanning k <= n steps (k < n only at the
end of an episode), as Acme's n-step transition adder defines it:

    reward   = r_t + gamma d_t r_{t+1} + ... + gamma^(k-1) (d_t ... d_{t+k-2}) r_{t+k-1}
    discount = gamma^(k-1) d_t d_{t+1} ... d_{t+k-1}

where r_t, d_t are the reward and discount of the timestep that action a_t led to.
The learner bootstraps with `reward + gamma * discount * V(next_obs)`, so a
termination (d = 0) never bootstraps and a time-limit end (d = 1) always does.
With n = 1 this is the plain `(r_t, d_t)`.
"""

from __future__ import annotations

import collections

import dm_env
import numpy as np
import torch

from agents.core import Adder
from agents.replay import ReplayBuffer


class NStepTransitionAdder(Adder):
    """Writes n-step transitions; each observation is written to replay once."""

    def __init__(self, replay: ReplayBuffer, n_step: int = 1, gamma: float = 0.99, *, lane: int = 0):
        if n_step < 1:
            raise ValueError(f"n_step must be >= 1, got {n_step}.")
        self._replay = replay
        self._n = n_step
        self._gamma = gamma
        self._lane = lane  # The replay lane of this adder's seed.
        self._pending: collections.deque = collections.deque()  # (slot, action, reward, discount)
        self._slot: int | None = None  # Slot of the latest observation.

    def reset(self) -> None:
        self._pending.clear()
        self._slot = None

    def add_first(self, timestep: dm_env.TimeStep) -> None:
        self.reset()
        self._slot = self._replay.add_observation(timestep.observation, self._lane)

    def add(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        if self._slot is None:
            raise RuntimeError("Adder.add() before add_first(): each episode starts with its FIRST timestep.")
        next_slot = self._replay.add_observation(next_timestep.observation, self._lane)
        self._pending.append((self._slot, action, float(next_timestep.reward), float(next_timestep.discount)))
        self._slot = next_slot
        if len(self._pending) == self._n:
            self._write_oldest(next_slot)
        if next_timestep.last():
            while self._pending:
                self._write_oldest(next_slot)
            self._slot = None

    def state_dict(self) -> dict:
        """The episode in progress: its latest slot and the steps not yet written."""
        pending = [(int(slot), torch.as_tensor(action), float(r), float(d)) for slot, action, r, d in self._pending]
        return {"slot": -1 if self._slot is None else int(self._slot), "pending": pending}

    def load_state_dict(self, state: dict) -> None:
        self._slot = None if state["slot"] < 0 else int(state["slot"])
        self._pending = collections.deque((s, a.numpy(), r, d) for s, a, r, d in state["pending"])

    def _write_oldest(self, next_slot: int) -> None:
        if self._n == 1:
            slot, action, reward, discount = self._pending.popleft()
            self._replay.add_transition(slot, action, reward, discount, next_slot, self._lane)
            return
        slot, action, reward, discount = self._pending[0]
        for _, _, r, d in list(self._pending)[1:]:
            discount *= self._gamma
            reward += discount * r
            discount *= d
        self._pending.popleft()
        self._replay.add_transition(slot, action, reward, discount, next_slot, self._lane)
