"""Does it learn? Trains seeds of one agent on one task through `launch.training.train.train`.

    python benchmarks/learn.py --env gym:InvertedPendulum-v5 --agent sspg --steps 20000 \
        --seeds 0 1 2 --start-steps 1000 --set actor_lr=1e-3 critic_lr=1e-3

`--agent` is a config variant: an agent (`sspg`, `sac`) or a preset (`official`,
`paper`); `--label` names a variant of your own (`--label tanh-gaussian --set ...`).
Each seed is an ordinary training run in `<out>/<env>/<label>-seed<k>/`
(config.json, metrics/, checkpoints/), evaluated as training is: a separate
environment, the mean action `tanh(mu)`. Rerunning resumes an unfinished seed from
its checkpoint and skips a finished one (its eval.csv reaches `--steps`; the
committed logs hold no checkpoints). `--group` trains the seeds as one process
(`num_seeds`, seeds as a batch axis) in `<out>/<env>/<label>-seeds<a>-<b>/seed<k>/`;
`--precision bfloat16` runs the update's matmuls in bfloat16. `eval/plot.py` draws
the curves; `python -m eval.results.studies.learning <out>` checks them against the bars.
"""

from __future__ import annotations

import argparse
import ast
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from configs import base  # noqa: E402
from launch.loggers import read_rows  # noqa: E402
from launch.training.resolve import SEED_DIR  # noqa: E402
from launch.training.train import USER_ERRORS, train  # noqa: E402


def _finished(workdir: str, seeds: tuple[int, ...], steps: int) -> bool:
    """Every seed's eval.csv reaches `steps` and no checkpoint is left (train() resumes one itself)."""
    if os.path.isdir(os.path.join(workdir, "checkpoints")):
        return False
    where = [workdir] if len(seeds) == 1 else [os.path.join(workdir, SEED_DIR.format(s)) for s in seeds]
    for seed_dir in where:
        path = os.path.join(seed_dir, "metrics", "eval.csv")
        if not os.path.exists(path):
            return False
        _, rows = read_rows(path)
        if not rows or int(float(rows[-1]["step"])) < steps:
            return False
    return True


def _parse_setting(text: str) -> tuple[str, object]:
    key, _, value = text.partition("=")
    try:
        return f"agent.{key}", ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return f"agent.{key}", value


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--agent", default="sspg", help="an agent or preset: sspg, sac, official, paper")
    parser.add_argument("--label", help="the variant's name in folders and plots (default: --agent)")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--eval-every", type=int, default=2000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--start-steps", type=int, help="default: the variant's own")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="agent config overrides")
    parser.add_argument("--checkpoint-every", type=int, default=10_000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default="benchmarks/results/learn")
    parser.add_argument("--group", action="store_true", help="train the seeds as one group (one process)")
    parser.add_argument("--precision", default="float32", choices=["float32", "bfloat16"])
    args = parser.parse_args()
    groups = [tuple(args.seeds)] if args.group else [(seed,) for seed in args.seeds]
    for seeds in groups:
        seed = seeds[0]
        config = base.make(env=args.env, name="learn", variant=args.agent, num_steps=args.steps)
        settings = {"seed": seed, "eval_every": args.eval_every, "eval_episodes": args.eval_episodes}
        settings.update(seeds=seeds if args.group else None, precision=args.precision)
        settings.update(threads=args.threads, progress=False, checkpoint_every=args.checkpoint_every)
        if args.start_steps is not None:
            settings["start_steps"] = args.start_steps
        settings.update(dict(_parse_setting(kv) for kv in args.set))
        label = args.label or args.agent
        if args.label:
            settings["variant"] = args.label
        which = f"seeds{seeds[0]}-{seeds[-1]}" if args.group else f"seed{seed}"
        settings["workdir"] = os.path.join(args.out, args.env.replace(":", "_"), f"{label}-{which}")
        if _finished(settings["workdir"], seeds, args.steps):
            print(f"{args.env} {label} seeds {list(seeds)}: finished, skipped ({settings['workdir']})")
            continue
        try:
            base.apply(config, settings)
            summary = train(config)
        except (*USER_ERRORS, KeyError, TypeError, AttributeError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        returns = [row["eval_return_mean"] for row in summary["last_eval"]]
        print(f"{args.env} {label} seeds {list(seeds)}: step {summary['steps']} eval {returns}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
