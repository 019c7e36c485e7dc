"""Training throughput (acting plus one update per step) of seed groups and bfloat16, against Stable-Baselines3 SAC.

    python benchmarks/throughput.py [--chunk 100] [--rounds 36] [--tasks gym:Walker2d-v5 dmc:walker-walk]
        [--groups 1:float32 5:float32 5:bfloat16 1:bfloat16]

Same sizes for every contender: batch 256, two hidden layers of 256, one update
per environment step, the same torch thread count. A group contender `K:precision`
is one SSPG process training K seeds in lockstep (`num_seeds=K`); its rate is counted
in seed-steps per second (K x environment steps per second), what a campaign of many
seeds is paid in. Each contender is built once per task and first fills replay with
random actions (not timed); then the contenders take turns, `--chunk` timed steps
each, for `--rounds` rounds (the order rotates). The machine is shared and its speed
drifts over minutes, so each ratio is the median over rounds of the round's paired
ratio against ours K=1 float32 (and against SB3 SAC), with a 95% bootstrap interval
for that median (resampling rounds). The matmul rates of `torch.mm` at 256x256x256
in float32 and bfloat16 on the same threads are printed first: the machine's limit.
sbx (SB3 in JAX) is timed too where `sbx` is importable.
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
from agents import precision as precisions  # noqa: E402


def _ours(name: str, agent_config: dict, warmup: int, device: str, num_seeds: int = 1, precision: str = "float32"):
    """Returns `run(steps)` for our agent training `num_seeds` seeds, after `warmup` untimed steps."""
    envs = [environments.make(name, seed=seed) for seed in range(num_seeds)]
    seeds = tuple(range(num_seeds))
    agent = agents.make_agent(
        agent_config, envs[0], seeds=seeds, start_steps=warmup, device=device, precision=precision
    )
    loop = agents.EnvironmentLoop(envs, agent)
    loop.run(num_steps=warmup)
    return lambda steps: loop.run(num_steps=steps)


def matmul_rates(threads: int, size: int = 256, seconds: float = 1.0) -> dict[str, float]:
    """GFLOP/s of `torch.mm` on `size`-square matrices, float32 and bfloat16."""
    rates = {}
    for dtype in (torch.float32, torch.bfloat16):
        a, b = torch.randn(size, size, dtype=dtype), torch.randn(size, size, dtype=dtype)
        for _ in range(20):
            torch.mm(a, b)
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            for _ in range(50):
                torch.mm(a, b)
            n += 50
        rates[str(dtype).split(".")[-1]] = 2 * size**3 * n / (time.perf_counter() - start) / 1e9
    return rates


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


def _sac_library(sac_class, name: str, warmup: int, total: int, **kwargs):
    """Returns `run(steps)` for a Stable-Baselines3-style SAC class at our sizes, after `warmup` untimed steps."""
    import gymnasium

    env = gymnasium.make(name[4:]) if name.startswith("gym:") else _GymView.make(name)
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
    model.learn(total_timesteps=warmup)
    return lambda steps: model.learn(total_timesteps=steps, reset_num_timesteps=False)


def _sb3(name: str, warmup: int, total: int, device: str):
    """Stable-Baselines3 SAC (PyTorch)."""
    from stable_baselines3 import SAC

    return _sac_library(SAC, name, warmup, total, device=device)


def _sbx(name: str, warmup: int, total: int):
    """sbx SAC (Stable-Baselines3 in JAX), or None where sbx is not installed."""
    try:
        from sbx import SAC
    except ImportError:
        return None
    return _sac_library(SAC, name, warmup, total)


def _median_interval(ratios: list[float], resamples: int = 10_000) -> tuple[float, float]:
    """A 95% percentile-bootstrap interval for the median of `ratios` (rounds resampled)."""
    rng = np.random.default_rng(0)
    samples = rng.choice(np.asarray(ratios), size=(resamples, len(ratios)))
    low, high = np.percentile(np.median(samples, axis=1), [2.5, 97.5])
    return float(low), float(high)


REFERENCE = "K1-float32"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["gym:Walker2d-v5", "dmc:walker-walk"])
    parser.add_argument("--chunk", type=int, default=100, help="timed steps per contender per round")
    parser.add_argument("--rounds", type=int, default=36)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--device", default="cpu")
    parser.add_argument(
        "--groups", nargs="+", default=["1:float32", "5:float32", "5:bfloat16", "1:bfloat16"], help="K:precision"
    )
    parser.add_argument("--no-sb3", action="store_true", help="leave Stable-Baselines3 SAC out")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    total = args.chunk * args.rounds
    print(f"torch {torch.__version__}, {args.threads} threads, device {args.device}, ", end="")
    print(f"{args.rounds} rounds of {args.chunk} timed steps per contender")
    if args.device == "cpu":
        rates = matmul_rates(args.threads)
        print("torch.mm 256x256x256: " + ", ".join(f"{k} {v:.0f} GFLOP/s" for k, v in rates.items()))
    print(
        f"{'task':<20}{'contender':<14}{'seed-steps/s':>13}{'x K1-fp32':>11}   95% interval   "
        f"{'x SB3 SAC':>9}   95% interval"
    )
    for name in args.tasks:
        torch.manual_seed(0)
        contenders, seeds_of, untimed = {}, {}, []
        for group in args.groups:
            k, precision = group.split(":")
            key = f"K{k}-{precision}"
            if precision == "bfloat16" and not precisions.bfloat16_supported(torch.device(args.device)):
                untimed.append(key)  # It would be refused (agents/precision.py): a float32 run under its label.
                continue
            contenders[key] = _ours(name, {"name": "sspg"}, args.warmup, args.device, int(k), precision)
            seeds_of[key] = int(k)
        if REFERENCE not in contenders:
            raise SystemExit(f"--groups must include the reference 1:float32, got {args.groups}.")
        if not args.no_sb3:
            contenders["sb3-sac"] = _sb3(name, args.warmup, total, args.device)
        sbx = _sbx(name, args.warmup, total)
        if sbx is not None:
            contenders["sbx-sac"] = sbx
        keys = list(contenders)
        seconds: dict[str, list[float]] = {k: [] for k in keys}
        for r in range(args.rounds):
            for key in keys[r % len(keys) :] + keys[: r % len(keys)]:
                start = time.perf_counter()
                contenders[key](args.chunk)
                seconds[key].append(time.perf_counter() - start)
        for key in keys:
            k = seeds_of.get(key, 1)
            rate = k * total / sum(seconds[key])
            cells = []
            for base in (REFERENCE, "sb3-sac"):
                if base not in seconds:
                    cells.append(f"{'-':>10}   {'':<13}")
                    continue
                ratios = [k * b / t for t, b in zip(seconds[key], seconds[base])]
                low, high = _median_interval(ratios)
                cells.append(f"{statistics.median(ratios):>9.2f}x   {low:.2f}-{high:.2f}   ")
            print(f"{name:<20}{key:<14}{rate:>13.1f}{cells[0]}{cells[1]}")
        for key in untimed:
            print(f"{name:<20}{key:<14}no bfloat16 matmuls on this {args.device}: not timed")
        if sbx is None:
            print(f"{name:<20}sbx-sac       not installed (pip install sbx-rl): not timed")


if __name__ == "__main__":
    main()
