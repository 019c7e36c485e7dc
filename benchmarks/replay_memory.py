"""Resident memory of a full 1M-transition replay buffer for Humanoid-v5 (348-dim observations).

    python benchmarks/replay_memory.py [--capacity 1000000]

Fills the buffer through the adder with episodes of 1000 steps, then prints the
process's resident set size before and after, and the buffer's own bytes.
"""

from __future__ import annotations

import argparse
import os
import sys

import dm_env
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from agents.adders import NStepTransitionAdder  # noqa: E402
from agents.replay import ReplayBuffer  # noqa: E402


def resident_gib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 2**20
    raise RuntimeError("VmRSS not found in /proc/self/status")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--capacity", type=int, default=1_000_000)
    parser.add_argument("--obs-dim", type=int, default=348)
    parser.add_argument("--action-dim", type=int, default=17)
    args = parser.parse_args()
    before = resident_gib()
    replay = ReplayBuffer(args.capacity, args.obs_dim, args.action_dim)
    adder = NStepTransitionAdder(replay)
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((1001, args.obs_dim)).astype(np.float32)
    action = np.zeros(args.action_dim, np.float32)
    steps = 0
    while steps < args.capacity:
        adder.add_first(dm_env.restart(obs[0]))
        for t in range(1, 1001):
            ts = dm_env.truncation(1.0, obs[t]) if t == 1000 else dm_env.transition(1.0, obs[t])
            adder.add(action, ts)
        steps += 1000
    after = resident_gib()
    print(f"capacity {args.capacity} slots, obs {args.obs_dim}, action {args.action_dim}")
    print(f"transitions sampleable: {len(replay)}")
    print(f"buffer arrays: {replay.nbytes / 2**30:.3f} GiB")
    print(f"resident before: {before:.3f} GiB, after filling: {after:.3f} GiB (budget 1.6 GiB)")


if __name__ == "__main__":
    main()
