"""A preallocated replay buffer that stores each observation once.

Slots hold observations in the order they were seen. A transition starting at
slot `i` stores its action, (n-step) reward and discount, and the slot of its
bootstrap observation; `next_obs` is read from that slot, so an episode of T
steps takes T + 1 observation slots instead of 2T. The slot of an episode's LAST
observation starts no transition. Capacity counts slots.

A buffer holds one lane per seed of a group (K lanes, K = 1 for a single run): one
preallocated array with a leading seed axis, each lane with its own cursor, contents
and sampling RNG; `sample` draws one batch per lane, `[K, B, ...]`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch


class Batch(NamedTuple):
    """Transitions `(obs, action, reward, discount, next_obs)` as `[K, B, ...]` tensors on one device.

    `discount` is the one the learner multiplies by gamma: 0 at a termination, 1 at a
    time limit (for n-step, gamma^(n-1) times the product of the env discounts).
    """

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    discount: torch.Tensor
    next_obs: torch.Tensor


REPLAY_STREAM = 1  # Seed s samples its replay from `default_rng([s, REPLAY_STREAM])`.


class ReplayBuffer:
    """Uniform replay over preallocated arrays, `capacity` observation slots per seed.

    Args:
      capacity: observation slots per lane.
      obs_dim, action_dim: sizes.
      seeds: one lane per seed; lane k samples with its own generator from `seeds[k]`.
      device: where sampled batches go.
    """

    def __init__(self, capacity: int, obs_dim: int, action_dim: int, *, seeds=(0,), device="cpu"):
        if capacity < 2:
            raise ValueError(f"Replay capacity must be at least 2, got {capacity}.")
        k = len(seeds)
        self.capacity = capacity
        self.num_seeds = k
        self.device = torch.device(device)
        # A copy to a GPU runs beside the host only from pinned memory (`non_blocking` does nothing without it).
        self.pins = self.device.type == "cuda"
        self.obs = np.zeros((k, capacity, obs_dim), np.float32)
        self.action = np.zeros((k, capacity, action_dim), np.float32)
        self.reward = np.zeros((k, capacity), np.float32)
        self.discount = np.zeros((k, capacity), np.float32)
        self.next_slot = np.full((k, capacity), -1, np.int64)
        self.valid = np.zeros((k, capacity), bool)
        self._n_valid = [0] * k
        self._cursor = [0] * k  # The slot the next observation of each lane goes to.
        self._filled = [0] * k  # Slots written at least once.
        self._max_lookback = [1] * k
        self._rngs = [np.random.default_rng([int(seed), REPLAY_STREAM]) for seed in seeds]
        self._lanes = np.arange(k)[:, None]

    def __len__(self) -> int:
        """The number of transitions every lane can sample (the fewest of any lane)."""
        return min(self._n_valid)

    @property
    def nbytes(self) -> int:
        """Bytes the arrays take once filled."""
        arrays = (self.obs, self.action, self.reward, self.discount, self.next_slot, self.valid)
        return sum(a.nbytes for a in arrays)

    @staticmethod
    def bytes_for(capacity: int, obs_dim: int, action_dim: int, num_seeds: int, filled: int | None = None) -> int:
        """The memory the arrays will take with `filled` slots of each lane written (all, by default), before
        any is made (a group's memory, checked at the door). `next_slot` is written whole at creation."""
        filled = capacity if filled is None else min(filled, capacity)
        per_slot = 4 * (obs_dim + action_dim) + 4 + 4 + 1  # obs, action, reward, discount, valid.
        return num_seeds * (filled * per_slot + capacity * 8)

    def add_observation(self, observation: np.ndarray, lane: int = 0) -> int:
        """Writes one observation to `lane`'s next slot (evicting its oldest); returns the slot."""
        slot = self._cursor[lane]
        self._invalidate(lane, slot)
        # Transitions whose bootstrap slot is overwritten now point at another episode.
        for back in range(1, self._max_lookback[lane] + 1):
            prev = (slot - back) % self.capacity
            if self.next_slot[lane, prev] == slot:
                self._invalidate(lane, prev)
        self.obs[lane, slot] = observation
        self._cursor[lane] = (slot + 1) % self.capacity
        self._filled[lane] = min(self._filled[lane] + 1, self.capacity)
        return slot

    def add_transition(self, slot: int, action, reward: float, discount: float, next_slot: int, lane: int = 0) -> None:
        """Makes the observation in `slot` of `lane` the start of a transition bootstrapping from `next_slot`."""
        self.action[lane, slot] = action
        self.reward[lane, slot] = reward
        self.discount[lane, slot] = discount
        self.next_slot[lane, slot] = next_slot
        self._max_lookback[lane] = max(self._max_lookback[lane], (next_slot - slot) % self.capacity)
        if not self.valid[lane, slot]:
            self.valid[lane, slot] = True
            self._n_valid[lane] += 1

    def _invalidate(self, lane: int, slot: int) -> None:
        if self.valid[lane, slot]:
            self.valid[lane, slot] = False
            self._n_valid[lane] -= 1
        self.next_slot[lane, slot] = -1

    def sample(self, batch_size: int) -> Batch:
        """`batch_size` transitions per lane, drawn uniformly with replacement, `[K, B, ...]`."""
        if min(self._n_valid) == 0:
            raise ValueError("Cannot sample from a replay buffer that holds no transition yet.")
        idx = np.empty((self.num_seeds, batch_size), np.int64)
        for lane, rng in enumerate(self._rngs):
            row = rng.integers(0, self._filled[lane], batch_size)
            # Non-starting slots (LAST observations, pending steps) are about 1/T of them: redraw.
            bad = ~self.valid[lane, row]
            while bad.any():
                row[bad] = rng.integers(0, self._filled[lane], int(bad.sum()))
                bad = ~self.valid[lane, row]
            idx[lane] = row
        lanes = self._lanes
        nxt = self.next_slot[lanes, idx]
        arrays = (self.obs[lanes, idx], self.action[lanes, idx], self.reward[lanes, idx], self.discount[lanes, idx])
        arrays += (self.obs[lanes, nxt],)
        return Batch(*(self._to_device(a) for a in arrays))

    def _to_device(self, array: np.ndarray) -> torch.Tensor:
        """`array` on the device: on a GPU through pinned memory, so the copy overlaps the host's work.

        Pinned buffers come from torch's caching host allocator, which reuses one only after the
        copy out of it has finished, so a buffer is never overwritten while a copy reads it.
        """
        host = torch.from_numpy(array)
        if self.pins:
            host = host.pin_memory()
        return host.to(self.device, non_blocking=True)

    def state_dict(self) -> dict:
        """Contents and counters, as tensors and plain values (safe to save and load)."""
        n = max(self._filled)
        state = {name: torch.from_numpy(getattr(self, name)[:, :n].copy()) for name in _ARRAYS}
        state.update(
            cursor=list(self._cursor),
            filled=list(self._filled),
            max_lookback=list(self._max_lookback),
            rng=[rng.bit_generator.state for rng in self._rngs],
        )
        return state

    def load_state_dict(self, state: dict) -> None:
        n = state["obs"].shape[1]
        if state["obs"].shape[0] != self.num_seeds or n > self.capacity or state["obs"].shape[2:] != self.obs.shape[2:]:
            raise ValueError(
                f"Replay state holds {state['obs'].shape[0]} lanes of {n} slots of shape "
                f"{tuple(state['obs'].shape[2:])}; this buffer has {self.num_seeds} lanes of {self.capacity} "
                f"slots of shape {self.obs.shape[2:]}."
            )
        for name in _ARRAYS:
            getattr(self, name)[:, :n] = state[name].numpy()
        self.valid[:, n:] = False
        self.next_slot[:, n:] = -1
        self._n_valid = [int(v) for v in self.valid.sum(1)]
        self._cursor = [int(c) for c in state["cursor"]]
        self._filled = [int(f) for f in state["filled"]]
        self._max_lookback = [int(m) for m in state["max_lookback"]]
        for rng, rng_state in zip(self._rngs, state["rng"]):
            rng.bit_generator.state = rng_state


_ARRAYS = ("obs", "action", "reward", "discount", "next_slot", "valid")
