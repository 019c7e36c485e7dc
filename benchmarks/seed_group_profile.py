"""Where a training step of a seed group spends its time: torch's profiler over full training steps.

    python benchmarks/seed_group_profile.py --env gym:Walker2d-v5 --num-seeds 5 --precision bfloat16

Builds SSPG (defaults, batch 256, 256x256) for K seeds, fills replay with `--warmup`
random steps, then profiles `--steps` training steps (acting, environments, one
update per step) and prints the operators by self CPU time, and how the step splits
into update, acting and environment (wall clock, timed separately over the same steps).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import torch
from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="gym:Walker2d-v5")
    parser.add_argument("--num-seeds", type=int, default=5)
    parser.add_argument("--precision", default="float32", choices=["float32", "bfloat16"])
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--rows", type=int, default=25)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    seeds = tuple(range(args.num_seeds))
    envs = [environments.make(args.env, seed=s) for s in seeds]
    agent = agents.make_agent({"name": "sspg"}, envs[0], seeds=seeds, start_steps=args.warmup, precision=args.precision)
    loop = agents.EnvironmentLoop(envs, agent)
    loop.run(num_steps=args.warmup + 50)

    # The split: the same number of each part, timed on its own.
    obs = [env.reset().observation for env in envs]
    start = time.perf_counter()
    for _ in range(args.steps):
        agent.learner.step()
    update = (time.perf_counter() - start) / args.steps
    import numpy as np

    stacked = np.stack(obs)
    start = time.perf_counter()
    for _ in range(args.steps):
        actions = agent.actor.select_action(stacked)
    act = (time.perf_counter() - start) / args.steps
    start = time.perf_counter()
    for _ in range(args.steps):
        for env, action in zip(envs, actions):
            if env.step(action).last():
                env.reset()
    env_time = (time.perf_counter() - start) / args.steps
    total = update + act + env_time
    print(
        f"{args.env}, K={args.num_seeds}, {args.precision}, {args.threads} threads: per lockstep step "
        f"update {update * 1e3:.2f} ms ({update / total:.0%}), acting {act * 1e3:.2f} ms ({act / total:.0%}), "
        f"{args.num_seeds} environments {env_time * 1e3:.2f} ms ({env_time / total:.0%})"
    )
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        loop.run(num_steps=args.steps)
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=args.rows))


if __name__ == "__main__":
    main()
