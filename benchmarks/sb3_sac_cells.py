"""A peer on our protocol: Stable-Baselines3's SAC trained and evaluated as our cells are, one arm `sb3-sac`.

    python benchmarks/sb3_sac_cells.py --env=gym:Hopper-v5 --dir=benchmarks/results/sac_parity

SB3's SAC with its own defaults (lr 3e-4, batch 256, 256x256, tau 0.005, gamma 0.99, alpha learned
from 1.0 toward -|A|, one update a step, time-limit ends bootstrapped), but `learning_starts=10000`:
10k uniform random steps first, as our cells (and no update during them, unlike ours). Each seed s
trains on `gymnasium.make(env)` seeded s and is evaluated as our runs are: 10 episodes of the
deterministic policy every 10k steps (and at step 0's end of training, 100k) on our own evaluation
environment, `environments.make(env, s + 10000)`, so the episodes are the ones our seed s meets.

It writes the layout of a sweep's cell, `<dir>/<env>/sb3-sac/seeds0-4/seed<k>/` with `config.json`
(agent `sb3-sac`, the library and its version, SB3's settings), `metrics/eval.csv` and
`metrics/train.csv` (one row an episode), so `eval/table.py` reads it as one more arm; then
`cell.json` (steps, seconds, the machine) once every seed has finished. One torch thread a run.

Resuming is by seed: a seed whose `eval.csv` reaches the budget (`done` in its folder) is kept, a
partial one is started again from step 0 (SB3's replay is a pickle, and we unpickle nothing).

What it costs. Measured from the first cell, Hopper-v5 (2026-12-20, a 2-core AMD EPYC, one thread, a cell of
ours on the other core, test runs beside it at times): seeds 0-3 took 1813, 1534, 1571 and 1693 s for 100k
steps with their 10 evaluations, about 60 steps a second once updates begin (the first 10k random steps take
5 s): about 27 minutes a seed, 2.3 hours a cell of 5 seeds. The second, Walker2d-v5 (same machine, a cell of
ours beside it, a test run at lower priority during seeds 3-4): 1852, 1933, 1892, 1568 and 1527 s, 57.0 steps
a second over the cell. Each cell's `cell.json` records its seconds per seed and its steps a second.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from launch.loggers.csv import CSVLogger, read_rows  # noqa: E402
from launch.sweeping.machine import machine  # noqa: E402
from launch.sweeping.records import CELL_FILE  # noqa: E402

ARM = "sb3-sac"
DONE = "done"  # A seed that reached its budget.


def seed_dir(directory: str, env: str, seeds: list[int], seed: int) -> str:
    """Where seed `seed` of the cell of `seeds` goes: as a sweep lays out a group of seeds."""
    group = f"seed{seeds[0]}" if len(seeds) == 1 else f"seeds{seeds[0]}-{seeds[-1]}"
    return os.path.join(directory, env.replace(":", "_"), ARM, group, f"seed{seed}")


def evaluate(model, env, episodes: int) -> tuple[float, float]:
    """Mean and std of `episodes` returns of `model`'s deterministic policy on our dm_env `env`."""
    spec = env.action_spec()
    low, high = model.action_space.low, model.action_space.high
    returns = []
    for _ in range(episodes):
        timestep, total = env.reset(), 0.0
        while not timestep.last():
            action, _ = model.predict(timestep.observation, deterministic=True)
            # SB3 acts in the task's bounds; our environments take [-1, 1] (the same for MuJoCo's locomotion).
            scaled = 2.0 * (np.asarray(action, np.float64) - low) / (high - low) - 1.0
            timestep = env.step(np.clip(scaled, -1.0, 1.0).astype(spec.dtype))
            total += float(timestep.reward)
        returns.append(total)
    return float(np.mean(returns)), float(np.std(returns))


def run_seed(env_name: str, seed: int, workdir: str, steps: int, eval_every: int, eval_episodes: int, start: int):
    """Trains SB3's SAC for `steps` on `env_name` with `seed`, logging our metrics in `workdir`."""
    import gymnasium
    import stable_baselines3
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger

    import environments

    torch.set_num_threads(1)
    if os.path.isdir(workdir):
        shutil.rmtree(workdir)  # A partial seed starts again (see the module's docstring).
    os.makedirs(workdir)
    settings = {"learning_starts": start, "buffer_size": 1_000_000, "policy": "MlpPolicy"}
    config = {
        "env": env_name,
        "seed": seed,
        "seeds": None,
        "num_steps": steps,
        "eval_every": eval_every,
        "eval_episodes": eval_episodes,
        "precision": "float32",
        "variant": None,
        "threads": 1,
        "agent": {
            "name": ARM,
            "library": "stable-baselines3",
            "version": stable_baselines3.__version__,
            "torch": torch.__version__,
            **{k: v for k, v in settings.items() if k != "policy"},
            "defaults": "SB3's own for everything else (lr 3e-4, batch 256, [256, 256], tau 0.005, ent_coef auto)",
        },
    }
    with open(os.path.join(workdir, "config.json"), "w") as f:
        json.dump(config, f, indent=2, sort_keys=True)
    eval_log = CSVLogger(os.path.join(workdir, "metrics", "eval.csv"))
    train_log = CSVLogger(os.path.join(workdir, "metrics", "train.csv"))
    eval_env = environments.make(env_name, seed + 10_000)
    began = time.time()

    class OurProtocol(BaseCallback):
        """Our evaluation every `eval_every` steps, and a train.csv row per finished episode."""

        def __init__(self):
            super().__init__()
            self.episodes = 0

        def _on_step(self) -> bool:
            step = self.num_timesteps
            for info in self.locals.get("infos", []):
                if "episode" in info:  # SB3's Monitor: the episode's return and length.
                    self.episodes += 1
                    train_log.write(
                        {
                            "step": step,
                            "episode": self.episodes,
                            "episode_return": float(info["episode"]["r"]),
                            "episode_length": int(info["episode"]["l"]),
                            "wall_time": time.time() - began,
                        }
                    )
            if step % eval_every == 0:
                mean, std = evaluate(self.model, eval_env, eval_episodes)
                eval_log.write(
                    {
                        "step": step,
                        "eval_return_mean": mean,
                        "eval_return_std": std,
                        "eval_episodes": eval_episodes,
                        "wall_time": time.time() - began,
                    }
                )
            return True

    model = SAC(
        settings["policy"],
        gymnasium.make(env_name.removeprefix("gym:")),
        learning_starts=start,
        buffer_size=settings["buffer_size"],
        seed=seed,
        verbose=0,
        device="cpu",
    )
    model.set_logger(Logger(folder=None, output_formats=[]))  # No log folder of SB3's own.
    model.learn(total_timesteps=steps, callback=OurProtocol())
    eval_log.close()
    train_log.close()
    seconds = time.time() - began
    with open(os.path.join(workdir, DONE), "w") as f:
        f.write(f"{seconds:.1f}\n")
    return seconds


def finished(workdir: str, steps: int) -> bool:
    """Whether a seed reached its budget: its `done` mark and an evaluation at `steps`."""
    path = os.path.join(workdir, "metrics", "eval.csv")
    if not (os.path.exists(os.path.join(workdir, DONE)) and os.path.exists(path)):
        return False
    return any(int(float(r["step"])) == steps for r in read_rows(path)[1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="a Gymnasium task, e.g. gym:Hopper-v5")
    parser.add_argument("--dir", required=True, help="the study's folder, e.g. benchmarks/results/sac_parity")
    parser.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated seeds, one cell")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--eval_every", type=int, default=10_000)
    parser.add_argument("--eval_episodes", type=int, default=10)
    parser.add_argument("--learning_starts", type=int, default=10_000)
    args = parser.parse_args(argv)
    if not args.env.startswith("gym:"):
        parser.error(f"--env {args.env!r}: SB3 trains Gymnasium tasks, e.g. gym:Hopper-v5.")
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        parser.error(f"--seeds {args.seeds!r}: comma-separated integers, e.g. 0,1,2,3,4.")
    if args.steps % args.eval_every:
        parser.error(f"--steps {args.steps} is not a multiple of --eval_every {args.eval_every}: no final evaluation.")
    cell = os.path.dirname(seed_dir(args.dir, args.env, seeds, seeds[0]))
    times = {}
    for seed in seeds:
        workdir = seed_dir(args.dir, args.env, seeds, seed)
        if finished(workdir, args.steps):
            with open(os.path.join(workdir, DONE)) as f:
                times[seed] = float(f.read())
            print(f"{args.env} {ARM} seed {seed}: finished earlier, kept", flush=True)
            continue
        print(f"{args.env} {ARM} seed {seed}: training {args.steps} steps", flush=True)
        times[seed] = run_seed(
            args.env, seed, workdir, args.steps, args.eval_every, args.eval_episodes, args.learning_starts
        )
        print(f"{args.env} {ARM} seed {seed}: done in {times[seed]:.0f} s", flush=True)
    import stable_baselines3
    import torch

    record = {
        "steps": args.steps,
        "seeds": seeds,
        "seconds_per_seed": {str(s): round(t, 1) for s, t in times.items()},
        "run_seconds": round(sum(times.values()), 1),
        "steps_per_second": round(args.steps * len(seeds) / sum(times.values()), 1),
        "library": f"stable-baselines3 {stable_baselines3.__version__}",
        **machine(threads=1, torch_version=torch.__version__),
    }
    with open(os.path.join(cell, CELL_FILE + ".tmp"), "w") as f:
        json.dump(record, f, indent=2, sort_keys=True)
    os.replace(os.path.join(cell, CELL_FILE + ".tmp"), os.path.join(cell, CELL_FILE))
    print(f"{cell}: {len(seeds)} seeds, {record['steps_per_second']} steps a second", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
