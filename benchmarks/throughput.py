"""Full training steps per second (acting plus one update per step) against Stable-Baselines3 SAC.

    python benchmarks/throughput.py [--steps 2000] [--tasks gym:Walker2d-v5 dmc:walker-walk]

Same sizes for every contender: batch 256, two hidden layers of 256, one update
per environment step, the same torch thread count. Each contender first fills
replay with random actions (not timed), then trains for `--steps` timed steps.
Contenders alternate within each of `--rounds` rounds; the table reports the
median rate and its ratio to SB3 SAC measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402


def _ours(name: str, agent_config: dict, warmup: int, steps: int, device: str) -> float:
    env = environments.make(name, seed=0)
    agent = agents.make_agent(agent_config, env, seed=0, start_steps=warmup, device=device)
    loop = agents.EnvironmentLoop(env, agent)
    loop.run(num_steps=warmup)
    start = time.perf_counter()
    loop.run(num_steps=steps)
    return steps / (time.perf_counter() - start)


class _GymView:
    """A dm_env TaskEnvironment seen as a Gymnasium env, for SB3 on dm_control tasks."""

    @staticmethod
    def make(name: str):
        import gymnasium

        class View(gymnasium.Env):
            def __init__(self):
                self._env = environments.make(name, seed=0)
                n, a = self._env.observation_spec().shape[0], self._env.action_spec().shape[0]
                self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (n,), np.float32)
                self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (a,), np.float32)

            def reset(self, *, seed=None, options=None):
                return self._env.reset().observation, {}

            def step(self, action):
                ts = self._env.step(action)
                terminated = ts.last() and ts.discount == 0
                return ts.observation, float(ts.reward), terminated, ts.last() and not terminated, {}

        return View()


def _sb3(name: str, warmup: int, steps: int, device: str) -> float:
    import gymnasium
    from stable_baselines3 import SAC

    env = gymnasium.make(name[4:]) if name.startswith("gym:") else _GymView.make(name)
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=warmup,
        batch_size=256,
        buffer_size=warmup + steps + 10,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        device=device,
        seed=0,
        verbose=0,
    )
    model.learn(total_timesteps=warmup)
    start = time.perf_counter()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["gym:Walker2d-v5", "dmc:walker-walk"])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-action-samples", type=int, nargs="+", default=[1])
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    contenders = {"sb3-sac": lambda n: _sb3(n, args.warmup, args.steps, args.device)}
    for n_samples in args.num_action_samples:
        cfg = {"name": "sspg", "num_action_samples": n_samples}
        contenders[f"sspg-N{n_samples}"] = lambda n, cfg=cfg: _ours(n, cfg, args.warmup, args.steps, args.device)
    contenders["sac"] = lambda n: _ours(n, {"name": "sac"}, args.warmup, args.steps, args.device)
    print(f"torch {torch.__version__}, {args.threads} threads, device {args.device}, ", end="")
    print(f"{args.steps} timed steps, {args.rounds} rounds")
    print(f"{'task':<20}{'contender':<12}{'steps/s':>10}{'x SB3 SAC':>11}")
    for name in args.tasks:
        rates: dict[str, list[float]] = {k: [] for k in contenders}
        for _ in range(args.rounds):
            for key, run in contenders.items():
                torch.manual_seed(0)
                rates[key].append(run(name))
        base = statistics.median(rates["sb3-sac"])
        for key, values in rates.items():
            rate = statistics.median(values)
            print(f"{name:<20}{key:<12}{rate:>10.1f}{rate / base:>10.2f}x")


if __name__ == "__main__":
    main()
