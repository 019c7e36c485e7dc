"""A preallocated replay buffer that stores each observation once.

Slots hold observations in the order they were seen. A transition starting at
slot `i` stores its action, (n-step) reward and discount, and the slot of its
bootstrap observation; `next_obs` is read from that slot, so an episode of T
steps takes T + 1 observation slots instead of 2T. The slot of an episode's LAST
observation starts no transition. Capacity counts slots.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch


class Batch(NamedTuple):
    """Transitions `(obs, action, reward, discount, next_obs)` as tensors on one device.

    `discount` is the one the learner multiplies by gamma: 0 at a termination, 1 at a
    time limit (for n-step, gamma^(n-1) times the product of the env discounts).
    """

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    discount: torch.Tensor
    next_obs: torch.Tensor


class ReplayBuffer:
    """Uniform replay over preallocated arrays, bounded by `capacity` observation slots."""

    def __init__(self, capacity: int, obs_dim: int, action_dim: int, *, seed: int = 0, device="cpu"):
        if capacity < 2:
            raise ValueError(f"Replay capacity must be at least 2, got {capacity}.")
        self.capacity = capacity
        self.device = torch.device(device)
        self.obs = np.empty((capacity, obs_dim), np.float32)
        self.action = np.empty((capacity, action_dim), np.float32)
        self.reward = np.empty((capacity,), np.float32)
        self.discount = np.empty((capacity,), np.float32)
        self.next_slot = np.full((capacity,), -1, np.int64)
        self.valid = np.zeros((capacity,), bool)
        self._n_valid = 0
        self._cursor = 0  # The slot the next observation goes to.
        self._filled = 0  # Slots written at least once.
        self._max_lookback = 1
        self._rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        """The number of transitions that can be sampled."""
        return self._n_valid

    @property
    def nbytes(self) -> int:
        """Bytes the arrays take once filled."""
        arrays = (self.obs, self.action, self.reward, self.discount, self.next_slot, self.valid)
        return sum(a.nbytes for a in arrays)

    def add_observation(self, observation: np.ndarray) -> int:
        """Writes one observation to the next slot (evicting the oldest); returns the slot."""
        slot = self._cursor
        self._invalidate(slot)
        # Transitions whose bootstrap slot is overwritten now point at another episode.
        for back in range(1, self._max_lookback + 1):
            prev = (slot - back) % self.capacity
            if self.next_slot[prev] == slot:
                self._invalidate(prev)
        self.obs[slot] = observation
        self._cursor = (slot + 1) % self.capacity
        self._filled = min(self._filled + 1, self.capacity)
        return slot

    def add_transition(self, slot: int, action, reward: float, discount: float, next_slot: int) -> None:
        """Makes the observation in `slot` the start of a transition bootstrapping from `next_slot`."""
        self.action[slot] = action
        self.reward[slot] = reward
        self.discount[slot] = discount
        self.next_slot[slot] = next_slot
        self._max_lookback = max(self._max_lookback, (next_slot - slot) % self.capacity)
        if not self.valid[slot]:
            self.valid[slot] = True
            self._n_valid += 1

    def _invalidate(self, slot: int) -> None:
        if self.valid[slot]:
            self.valid[slot] = False
            self._n_valid -= 1
        self.next_slot[slot] = -1

    def sample(self, batch_size: int) -> Batch:
        """`batch_size` transitions drawn uniformly, with replacement."""
        if self._n_valid == 0:
            raise ValueError("Cannot sample from a replay buffer that holds no transition yet.")
        idx = self._rng.integers(0, self._filled, batch_size)
        # Non-starting slots (LAST observations, pending steps) are about 1/T of them: redraw.
        bad = ~self.valid[idx]
        while bad.any():
            idx[bad] = self._rng.integers(0, self._filled, int(bad.sum()))
            bad = ~self.valid[idx]
        nxt = self.next_slot[idx]
        arrays = (self.obs[idx], self.action[idx], self.reward[idx], self.discount[idx], self.obs[nxt])
        return Batch(*(torch.from_numpy(a).to(self.device, non_blocking=True) for a in arrays))

    def state_dict(self) -> dict:
        """Contents and counters, as tensors and plain values (safe to save and load)."""
        n = self._filled
        return {
            "obs": torch.from_numpy(self.obs[:n].copy()),
            "action": torch.from_numpy(self.action[:n].copy()),
            "reward": torch.from_numpy(self.reward[:n].copy()),
            "discount": torch.from_numpy(self.discount[:n].copy()),
            "next_slot": torch.from_numpy(self.next_slot[:n].copy()),
            "valid": torch.from_numpy(self.valid[:n].copy()),
            "cursor": self._cursor,
            "filled": self._filled,
            "max_lookback": self._max_lookback,
            "rng": self._rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        n = int(state["filled"])
        if n > self.capacity or state["obs"].shape[1:] != self.obs.shape[1:]:
            raise ValueError(
                f"Replay state holds {n} slots of shape {tuple(state['obs'].shape[1:])}; this buffer has "
                f"{self.capacity} slots of shape {self.obs.shape[1:]}."
            )
        for name in ("obs", "action", "reward", "discount", "next_slot", "valid"):
            getattr(self, name)[:n] = state[name].numpy()
        self.valid[n:] = False
        self.next_slot[n:] = -1
        self._n_valid = int(self.valid.sum())
        self._cursor, self._filled = int(state["cursor"]), n
        self._max_lookback = int(state["max_lookback"])
        self._rng.bit_generator.state = state["rng"]
