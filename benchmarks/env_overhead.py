"""Steps per second of each raw simulator and of the project's wrapper around it.

    python benchmarks/env_overhead.py [--steps 5000] [--rounds 7]

Raw and wrapped runs alternate within each round, so machine noise hits both
alike; the table reports the best round of each (the least disturbed by other
load on the machine) and the wrapper's cost in percent.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import environments  # noqa: E402


def _time_raw_dmc(env, actions):
    raw = env.dm_control_env
    raw.reset()
    start = time.perf_counter()
    for a in actions:
        if raw.step(a).last():
            raw.reset()
    return len(actions) / (time.perf_counter() - start)


def _time_raw_gym(env, actions):
    raw = env.gym_env
    raw.reset(seed=0)
    low, high = raw.action_space.low, raw.action_space.high
    actions = [(a * (high - low) / 2 + (high + low) / 2).astype(raw.action_space.dtype) for a in actions]
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = raw.step(a)
        if terminated or truncated:
            raw.reset()
    return len(actions) / (time.perf_counter() - start)


def _time_wrapped(env, actions):
    env.reset()
    start = time.perf_counter()
    for a in actions:
        if env.step(a).last():
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--tasks", nargs="+", default=["dmc:walker-walk", "gym:Walker2d-v5"])
    args = parser.parse_args()
    print(f"{'task':<22}{'raw steps/s':>14}{'wrapped steps/s':>18}{'wrapper cost':>15}")
    for name in args.tasks:
        raw_env = environments.make(name, seed=0)
        wrapped = environments.make(name, seed=0)
        rng = np.random.default_rng(0)
        actions = list(rng.uniform(-1, 1, (args.steps, *wrapped.action_spec().shape)).astype(np.float32))
        time_raw = _time_raw_dmc if name.startswith("dmc:") else _time_raw_gym
        raw_rates, wrapped_rates = [], []
        for i in range(args.rounds):
            # Alternate which goes first, so neither always runs on a warmer cache.
            if i % 2:
                wrapped_rates.append(_time_wrapped(wrapped, actions))
                raw_rates.append(time_raw(raw_env, actions))
            else:
                raw_rates.append(time_raw(raw_env, actions))
                wrapped_rates.append(_time_wrapped(wrapped, actions))
        raw, wrap = max(raw_rates), max(wrapped_rates)
        print(f"{name:<22}{raw:>14.0f}{wrap:>18.0f}{100 * (raw / wrap - 1):>14.1f}%")


if __name__ == "__main__":
    main()
