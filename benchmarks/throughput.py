"""Full training steps per second (acting plus one update per step) against Stable-Baselines3 SAC.

    python benchmarks/throughput.py [--chunk 100] [--rounds 36] [--tasks gym:Walker2d-v5 dmc:walker-walk]

Same sizes for every contender: batch 256, two hidden layers of 256, one update
per environment step, the same torch thread count. Each contender is built once per
task and first fills replay with random actions (not timed); then the contenders
take turns, `--chunk` timed steps each, for `--rounds` rounds (the order rotates).
The machine is shared and its speed drifts over minutes, so the ratio reported is
the median over rounds of each round's paired ratio (contender / SB3 SAC, measured
seconds apart), with a 95% bootstrap interval for that median (resampling rounds) and
the lowest and highest round; steps/s is over all timed steps. Short chunks keep each
pair close in time; many rounds narrow the interval.
Our loop ends its episode at each chunk's end (one extra reset per chunk, counted
against us); SB3's `learn` carries its episode over.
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


def _ours(name: str, agent_config: dict, warmup: int, device: str):
    """Returns `run(steps)` for our agent, after `warmup` untimed steps."""
    env = environments.make(name, seed=0)
    agent = agents.make_agent(agent_config, env, seed=0, start_steps=warmup, device=device)
    loop = agents.EnvironmentLoop(env, agent)
    loop.run(num_steps=warmup)
    return lambda steps: loop.run(num_steps=steps)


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


def _sb3(name: str, warmup: int, total: int, device: str):
    """Returns `run(steps)` for Stable-Baselines3 SAC, after `warmup` untimed steps."""
    import gymnasium
    from stable_baselines3 import SAC

    env = gymnasium.make(name[4:]) if name.startswith("gym:") else _GymView.make(name)
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=warmup,
        batch_size=256,
        buffer_size=warmup + total + 10,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        device=device,
        seed=0,
        verbose=0,
    )
    model.learn(total_timesteps=warmup)
    return lambda steps: model.learn(total_timesteps=steps, reset_num_timesteps=False)


def _median_interval(ratios: list[float], resamples: int = 10_000) -> tuple[float, float]:
    """A 95% percentile-bootstrap interval for the median of `ratios` (rounds resampled)."""
    rng = np.random.default_rng(0)
    samples = rng.choice(np.asarray(ratios), size=(resamples, len(ratios)))
    low, high = np.percentile(np.median(samples, axis=1), [2.5, 97.5])
    return float(low), float(high)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["gym:Walker2d-v5", "dmc:walker-walk"])
    parser.add_argument("--chunk", type=int, default=100, help="timed steps per contender per round")
    parser.add_argument("--rounds", type=int, default=36)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--num-action-samples", type=int, nargs="+", default=[1])
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    total = args.chunk * args.rounds
    print(f"torch {torch.__version__}, {args.threads} threads, device {args.device}, ", end="")
    print(f"{args.rounds} rounds of {args.chunk} timed steps per contender")
    print(f"{'task':<20}{'contender':<12}{'steps/s':>10}{'x SB3 SAC':>11}   95% interval   lowest-highest round")
    for name in args.tasks:
        torch.manual_seed(0)
        contenders = {"sb3-sac": _sb3(name, args.warmup, total, args.device)}
        for n_samples in args.num_action_samples:
            cfg = {"name": "sspg", "num_action_samples": n_samples}
            contenders[f"sspg-N{n_samples}"] = _ours(name, cfg, args.warmup, args.device)
        contenders["sac"] = _ours(name, {"name": "sac"}, args.warmup, args.device)
        keys = list(contenders)
        seconds: dict[str, list[float]] = {k: [] for k in keys}
        for r in range(args.rounds):
            for key in keys[r % len(keys) :] + keys[: r % len(keys)]:
                start = time.perf_counter()
                contenders[key](args.chunk)
                seconds[key].append(time.perf_counter() - start)
        for key in keys:
            rate = total / sum(seconds[key])
            ratios = [b / t for t, b in zip(seconds[key], seconds["sb3-sac"])]
            low, high = _median_interval(ratios)
            spread = f"{low:.2f}-{high:.2f}      {min(ratios):.2f}-{max(ratios):.2f}"
            print(f"{name:<20}{key:<12}{rate:>10.1f}{statistics.median(ratios):>10.2f}x   {spread}")


if __name__ == "__main__":
    main()
