"""What the finiteness checks cost a training step: the guard's per-update check, and the door's check of
every reward and observation an environment returns, each timed against the step itself.

    python benchmarks/guard_cost.py [--task gym:Walker2d-v5] [--rounds 30] [--chunk 100]

The throughput benchmark drives the agent without `launch.training.train`'s hooks, so the
guard is measured here: rounds rotate `--chunk` training steps with the guard's
check after each update, without it, and without it and without the door's check
(`environments.base._check_finite`, made a no-op for those rounds); the report is
the median of the paired per-round ratios with a 95% bootstrap interval (as
`throughput.py`).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402
from benchmarks.throughput import _median_interval  # noqa: E402
from environments import base  # noqa: E402
from launch.training.guard import FinitenessGuard  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="gym:Walker2d-v5")
    parser.add_argument("--rounds", type=int, default=30)
    parser.add_argument("--chunk", type=int, default=100)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    env = environments.make(args.task, seed=0)
    agent = agents.make_agent({"name": "sspg"}, env, seeds=(0,), start_steps=1000)
    loop = agents.EnvironmentLoop(env, agent)
    loop.run(num_steps=1000)
    guard = FinitenessGuard(agent.learner.tensors)
    hooks = {"guarded": lambda step: guard.check_metrics(agent.metrics, step), "bare": None, "no door": None}
    door = base._check_finite
    seconds: dict[str, list[float]] = {k: [] for k in hooks}
    for r in range(args.rounds):
        for key in list(hooks)[r % 3 :] + list(hooks)[: r % 3]:
            base._check_finite = door if key != "no door" else lambda *a: None
            start = time.perf_counter()
            loop.run(num_steps=args.chunk, on_step=hooks[key])
            seconds[key].append(time.perf_counter() - start)
    base._check_finite = door
    ratios = [g / b for g, b in zip(seconds["guarded"], seconds["bare"])]
    low, high = _median_interval(ratios)
    door_ratios = [b / n for b, n in zip(seconds["bare"], seconds["no door"])]
    door_low, door_high = _median_interval(door_ratios)
    start = time.perf_counter()
    for _ in range(1000):
        guard._seen = None
        guard.check_metrics(agent.metrics, 0)
    check_us = (time.perf_counter() - start) * 1e3
    step_us = 1e6 * sum(seconds["bare"]) / (args.rounds * args.chunk)
    print(f"torch {torch.__version__}, {args.threads} threads, {args.task}, {args.rounds} rounds of {args.chunk} steps")
    print(f"step time with the guard / without: median {statistics.median(ratios):.4f} (95% {low:.4f}-{high:.4f})")
    print(f"one check alone: {check_us:.1f} us; one bare training step: {step_us:.0f} us ({check_us / step_us:.2%})")
    print(f"checkpoint-time tensor check: {_time(lambda: guard.check_tensors(0)) * 1e6:.0f} us")
    print(
        f"step time with the door's check / without: median {statistics.median(door_ratios):.4f} "
        f"(95% {door_low:.4f}-{door_high:.4f})"
    )
    obs = env.reset().observation
    door_us = _time(lambda: (door(env.name, "reward", 1.0, 0), door(env.name, "observation", obs, 0)), 2000) * 1e6
    print(f"one step's door check alone (a reward and an observation): {door_us:.1f} us ({door_us / step_us:.2%})")


def _time(fn, n: int = 50) -> float:
    start = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - start) / n


if __name__ == "__main__":
    main()
