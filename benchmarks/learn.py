"""Does it learn? Trains seeds of one agent on one task and logs deterministic evaluation returns.

    python benchmarks/learn.py --env gym:InvertedPendulum-v5 --agent sspg --steps 20000 \
        --seeds 0 1 2 --out benchmarks/results/learn

Writes `<out>/<env>/<agent>/seed<k>.csv` (columns: step, eval_mean, eval_std,
train_return, wall_s) and prints each evaluation as it happens. Evaluation uses
a separate environment seeded `1000 + seed` and the mean action `tanh(mu)`.
`benchmarks/learn_table.py <out>` turns the CSVs into the results table.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402
from agents.actors import FeedForwardActor  # noqa: E402


def run_seed(args, seed: int) -> None:
    torch.manual_seed(seed)
    env = environments.make(args.env, seed=seed)
    eval_env = environments.make(args.env, seed=1000 + seed)
    config = {"name": args.agent}
    if args.agent == "sspg":
        config["num_action_samples"] = args.num_action_samples
    agent = agents.make_agent(config, env, seed=seed, start_steps=args.start_steps)
    evaluator = FeedForwardActor(agent.learner.policy, deterministic=True)
    loop = agents.EnvironmentLoop(env, agent)
    path = os.path.join(args.out, args.env.replace(":", "_"), args.agent, f"seed{seed}.csv")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    start, last_return = time.time(), float("nan")
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["step", "eval_mean", "eval_std", "train_return", "wall_s"])
        step = 0
        while step < args.steps:
            # Whole episodes until the next evaluation point (the last one may be cut there).
            target = min(step + args.eval_every, args.steps)
            for result in loop.run(num_steps=target - step):
                last_return = result["episode_return"]
            step = target
            returns = agents.evaluate(eval_env, evaluator, args.eval_episodes)
            row = [step, f"{returns.mean():.2f}", f"{returns.std():.2f}", f"{last_return:.2f}", f"{time.time() - start:.0f}"]
            writer.writerow(row)
            f.flush()
            print(f"{args.env} {args.agent} seed {seed}: step {step} eval {returns.mean():.1f} ± {returns.std():.1f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--agent", default="sspg", choices=sorted(agents.AGENTS))
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--eval-every", type=int, default=2000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--start-steps", type=int, default=10_000)
    parser.add_argument("--num-action-samples", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default="benchmarks/results/learn")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for seed in args.seeds:
        run_seed(args, seed)


if __name__ == "__main__":
    main()
