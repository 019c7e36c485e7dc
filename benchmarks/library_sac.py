"""A Stable-Baselines3-style SAC at our sizes, and a worker that times one in its own process.

`make(sac_class, env, warmup, total)` builds SB3's or sbx's SAC with the settings every
throughput contender shares (batch 256, 256x256, one update per step). sbx (SB3 in JAX)
pins its own jax and gymnasium, so it is timed from a virtual environment of its own,
never ours: `benchmarks/throughput.py --sbx-python /path/to/venv/bin/python` starts

    /path/to/venv/bin/python benchmarks/library_sac.py gym:Walker2d-v5 WARMUP TOTAL

which builds sbx's SAC, trains `WARMUP` steps, prints `ready`, then for each line `N` on
its standard input trains `N` more steps and prints the seconds they took. This file
imports neither torch nor the project, so it runs in that venv as it is.
"""

from __future__ import annotations

import sys
import time


def make(sac_class, env, warmup: int, total: int, **kwargs):
    """`sac_class` (SB3's or sbx's SAC) on `env` at our sizes, trained `warmup` steps; returns `run(steps)`.

    Replay fills with random actions for `warmup` steps and 5 updates follow, as for our agent, so
    first-update costs (sbx's JAX compile of its update) fall outside the timing.
    """
    from stable_baselines3.common.logger import Logger  # sbx's venv has SB3 too: sbx is built on it.

    model = sac_class(
        "MlpPolicy",
        env,
        learning_starts=warmup,
        batch_size=256,
        buffer_size=warmup + total + 10,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        seed=0,
        verbose=0,
        **kwargs,
    )
    # SB3 otherwise makes a new log folder in the temporary directory at every `learn` call.
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.learn(total_timesteps=warmup + 5)
    return lambda steps: model.learn(total_timesteps=steps, reset_num_timesteps=False)


def _serve(task: str, warmup: int, total: int) -> None:
    """The worker: sbx SAC on a Gymnasium task, timed chunk by chunk on request."""
    import gymnasium
    from sbx import SAC

    if not task.startswith("gym:"):
        raise SystemExit(f"sbx is timed on Gymnasium tasks only (gym:...), got {task!r}.")
    run = make(SAC, gymnasium.make(task[4:]), warmup, total)
    print("ready", flush=True)
    for line in sys.stdin:
        start = time.perf_counter()
        run(int(line))
        print(f"{time.perf_counter() - start:.6f}", flush=True)


if __name__ == "__main__":
    _serve(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
