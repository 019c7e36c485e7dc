"""Does it learn? Trains seeds of one agent on one task and logs deterministic evaluation returns.

    python benchmarks/learn.py --env gym:InvertedPendulum-v5 --agent sspg --steps 20000 \
        --seeds 0 1 2 --start-steps 1000 --set actor_lr=1e-3 critic_lr=1e-3

Each seed gets a folder `<out>/<env>/<agent>-seed<k>/` laid out like a training
workdir (`config.json`, `metrics/eval.csv`), so `eval/plot.py` draws its curves;
`benchmarks/learn_table.py <out>` checks them against the bars. Evaluation uses a
separate environment seeded `1000 + seed` and the mean action `tanh(mu)`.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import json
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402
from agents.actors import FeedForwardActor  # noqa: E402
from launch.metrics import EVAL_COLUMNS, CSVLog  # noqa: E402


def run_seed(args, seed: int) -> None:
    torch.manual_seed(seed)
    env = environments.make(args.env, seed=seed)
    eval_env = environments.make(args.env, seed=1000 + seed)
    config = {"name": args.agent, **dict(_parse_setting(kv) for kv in args.set)}
    agent = agents.make_agent(config, env, seed=seed, start_steps=args.start_steps)
    evaluator = FeedForwardActor(agent.learner.policy, deterministic=True)
    loop = agents.EnvironmentLoop(env, agent)
    # The layout of a training workdir, so eval/plot.py reads these runs too.
    workdir = os.path.join(args.out, args.env.replace(":", "_"), f"{args.agent}-seed{seed}")
    os.makedirs(os.path.join(workdir, "metrics"), exist_ok=True)
    resolved = {"env": args.env, "seed": seed, "num_steps": args.steps, "start_steps": args.start_steps}
    resolved["agent"] = dataclasses.asdict(agents.make_config(config))
    with open(os.path.join(workdir, "config.json"), "w") as f:
        json.dump(resolved, f, indent=2, sort_keys=True)
    log = CSVLog(os.path.join(workdir, "metrics", "eval.csv"), EVAL_COLUMNS)
    start = time.time()
    while loop.total_steps < args.steps:
        # Train to the next evaluation point (the last episode before it may be cut there).
        loop.run(num_steps=min(args.eval_every, args.steps - loop.total_steps))
        returns = agents.evaluate(eval_env, evaluator, args.eval_episodes)
        row = {
            "step": loop.total_steps,
            "eval_return_mean": float(returns.mean()),
            "eval_return_std": float(returns.std()),
            "eval_episodes": len(returns),
            "wall_time": time.time() - start,
        }
        log.write(row)
        where = f"{args.env} {args.agent} seed {seed}: step {row['step']}"
        print(f"{where} eval {returns.mean():.1f} ± {returns.std():.1f}", flush=True)
    log.close()


def _parse_setting(text: str) -> tuple[str, object]:
    key, _, value = text.partition("=")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--agent", default="sspg", choices=sorted(agents.AGENTS))
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--eval-every", type=int, default=2000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--start-steps", type=int, default=10_000)
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="agent config overrides")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default="benchmarks/results/learn")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    for seed in args.seeds:
        run_seed(args, seed)


if __name__ == "__main__":
    main()
