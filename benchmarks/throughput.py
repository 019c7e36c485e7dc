"""Training throughput of our agent (seed groups, precisions, eager or compiled) against SB3 and sbx SAC.

    python benchmarks/throughput.py [--chunk 100] [--rounds 36] [--tasks gym:Walker2d-v5 dmc:walker-walk]
        [--groups 1:float32 1:float32:eager 5:float32] [--sbx-python /path/to/sbx-venv/bin/python]

Same sizes for every contender: batch 256, two hidden layers of 256, one update
per environment step, the same torch thread count. A group contender `K:precision`
is one SSPG process training K seeds in lockstep (`num_seeds=K`) with the compiled
update (the default, `agents/compiled.py`); `K:precision:eager` runs the update
eagerly. Its rate is counted in seed-steps per second (K x environment steps per
second), what a campaign of many seeds is paid in. Each contender is built once per
task and first fills replay with random actions and compiles (not timed); then the
contenders take turns, `--chunk` timed steps each, for `--rounds` rounds (the order
rotates). The machine is shared and its speed drifts over minutes, so each ratio is
the median over rounds of the round's paired ratio against ours K=1 float32 (and
against SB3 SAC), with a 95% bootstrap interval for that median (resampling rounds).

The machine's limit: `torch.mm` at 256x256x256 in float32 and bfloat16 on the same
threads, printed at the start and sampled again in every round (the median over a
task's rounds is its rate), and the FLOPs of one update of each group (counted by
torch's FLOP counter: the matmuls of forwards and backwards). Each contender's row
then says what fraction of that matmul rate its updates reach (update FLOPs x updates
per second / matmul rate): what is left is everything that is not a matmul.

sbx (SB3 in JAX) pins its own jax and gymnasium, so it is timed from a venv of its
own (`--sbx-python`, `benchmarks/library_sac.py`), on Gymnasium tasks only:
`python3 -m venv /tmp/sbx && /tmp/sbx/bin/pip install sbx-rl==0.28.0 "gymnasium[mujoco]"`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402
from agents import precision as precisions  # noqa: E402
from agents.compiled import clone_state  # noqa: E402
from benchmarks.timing import elapsed, synchronize  # noqa: E402


def _ours(name: str, agent_config: dict, warmup: int, device: str, num_seeds=1, precision="float32", compile=True):
    """Returns `(run(steps), learner)` for our agent training `num_seeds` seeds, after `warmup` untimed steps.

    The warm-up ends with a few updates, so a compiled update is compiled before timing starts.
    """
    envs = [environments.make(name, seed=seed) for seed in range(num_seeds)]
    seeds = tuple(range(num_seeds))
    agent = agents.make_agent(
        agent_config, envs[0], seeds=seeds, start_steps=warmup, device=device, precision=precision, compile=compile
    )
    loop = agents.EnvironmentLoop(envs, agent)
    loop.run(num_steps=warmup + 5)
    return (lambda steps: loop.run(num_steps=steps)), agent.learner


def update_flops(learner) -> int:
    """The FLOPs of one eager update of `learner` (matmuls, forward and backward), on one replay batch."""
    from torch.utils.flop_counter import FlopCounterMode

    snapshot = clone_state(learner.state_dict())
    counter = FlopCounterMode(display=False)
    with counter:
        learner.update(learner.replay.sample(learner.batch_size))
    learner.load_state_dict(snapshot)
    return counter.get_total_flops()


def matmul_rates(threads: int, size: int = 256, seconds: float = 1.0, device: str = "cpu") -> dict[str, float]:
    """GFLOP/s of `torch.mm` on `size`-square matrices, float32 and bfloat16, on `device`."""
    rates = {}
    for dtype in (torch.float32, torch.bfloat16):
        a, b = (torch.randn(size, size, dtype=dtype, device=device) for _ in range(2))
        for _ in range(20):
            torch.mm(a, b)
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            for _ in range(50):
                torch.mm(a, b)
            synchronize(device)  # A GPU's products are queued: count those it has run.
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


def _sb3(name: str, warmup: int, total: int, device: str):
    """Stable-Baselines3 SAC (PyTorch), in this process."""
    import gymnasium
    from stable_baselines3 import SAC

    from benchmarks import library_sac

    env = gymnasium.make(name[4:]) if name.startswith("gym:") else _GymView.make(name)
    return library_sac.make(SAC, env, warmup, total, device=device)


def _sbx(python: str, name: str, warmup: int, total: int):
    """sbx SAC (SB3 in JAX) in a process of `python`'s venv; returns `run(steps) -> seconds` it measured."""
    worker = os.path.join(os.path.dirname(os.path.abspath(__file__)), "library_sac.py")
    proc = subprocess.Popen(
        [python, worker, name, str(warmup), str(total)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    if proc.stdout.readline().strip() != "ready":
        raise SystemExit(f"sbx worker ({python}) did not start: run it by hand to see why.")

    def run(steps: int) -> float:
        proc.stdin.write(f"{steps}\n")
        proc.stdin.flush()
        return float(proc.stdout.readline())

    return run


def _median_interval(ratios: list[float], resamples: int = 10_000) -> tuple[float, float]:
    """A 95% percentile-bootstrap interval for the median of `ratios` (rounds resampled)."""
    rng = np.random.default_rng(0)
    samples = rng.choice(np.asarray(ratios), size=(resamples, len(ratios)))
    low, high = np.percentile(np.median(samples, axis=1), [2.5, 97.5])
    return float(low), float(high)


REFERENCE = "K1-float32"
BASES = (REFERENCE, "sb3-sac", "sbx-sac")  # The columns of ratios, where each was timed.


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["gym:Walker2d-v5", "dmc:walker-walk"])
    parser.add_argument("--chunk", type=int, default=100, help="timed steps per contender per round")
    parser.add_argument("--rounds", type=int, default=36)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--device", default="cpu")
    parser.add_argument(
        "--groups", nargs="+", default=["1:float32", "1:float32:eager", "5:float32"], help="K:precision[:eager]"
    )
    parser.add_argument("--no-sb3", action="store_true", help="leave Stable-Baselines3 SAC out")
    parser.add_argument("--sbx-python", help="the python of a venv with sbx-rl: times sbx SAC on gym: tasks")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    total = args.chunk * args.rounds
    print(f"torch {torch.__version__}, {args.threads} threads, device {args.device}, ", end="")
    print(f"{args.rounds} rounds of {args.chunk} timed steps per contender")
    # At the start; the fractions below use the rate measured in each task's rounds.
    rates = matmul_rates(args.threads, device=args.device)
    print("torch.mm 256x256x256: " + ", ".join(f"{k} {v:.0f} GFLOP/s" for k, v in rates.items()))
    print(
        f"{'task':<20}{'contender':<20}{'seed-steps/s':>13}"
        + "".join(f"{'x ' + b:>14}   95% interval" for b in BASES)
        + f"{'GFLOP/update':>14}{'of mm rate':>12}"
    )
    for name in args.tasks:
        torch.manual_seed(0)
        contenders, seeds_of, flops, untimed = {}, {}, {}, []
        for group in args.groups:
            k, precision, *variant = group.split(":")
            key = f"K{k}-{precision}" + "".join(f"-{v}" for v in variant)
            if precision == "bfloat16" and not precisions.bfloat16_supported(torch.device(args.device)):
                untimed.append(key)  # It would be refused (agents/precision.py): a float32 run under its label.
                continue
            compile = "eager" not in variant
            run, learner = _ours(name, {"name": "sspg"}, args.warmup, args.device, int(k), precision, compile)
            contenders[key], seeds_of[key] = run, int(k)
            flops[key] = (update_flops(learner), precision)
        if REFERENCE not in contenders:
            raise SystemExit(f"--groups must include the reference 1:float32, got {args.groups}.")
        if not args.no_sb3:
            contenders["sb3-sac"] = _sb3(name, args.warmup, total, args.device)
        if args.sbx_python and name.startswith("gym:"):
            contenders["sbx-sac"] = _sbx(args.sbx_python, name, args.warmup, total)
        keys = list(contenders)
        seconds: dict[str, list[float]] = {k: [] for k in keys}
        mm: dict[str, list[float]] = {}
        for r in range(args.rounds):
            # The machine's speed drifts: the matmul rate is sampled in every round as well.
            for dtype, rate in matmul_rates(args.threads, seconds=0.2, device=args.device).items():
                mm.setdefault(dtype, []).append(rate)
            for key in keys[r % len(keys) :] + keys[: r % len(keys)]:
                took, measured = elapsed(args.device, contenders[key], args.chunk)
                # The sbx worker measures its own chunk (no pipe in it); ours are timed here, the device waited for.
                seconds[key].append(measured if isinstance(measured, float) else took)
        for key in keys:
            k = seeds_of.get(key, 1)
            rate = k * total / sum(seconds[key])
            cells = []
            for base in BASES:
                if base not in seconds:
                    cells.append(f"{'-':>13}   {'':<13}")
                    continue
                ratios = [k * b / t for t, b in zip(seconds[key], seconds[base])]
                low, high = _median_interval(ratios)
                cells.append(f"{statistics.median(ratios):>12.2f}x   {low:.2f}-{high:.2f}   ")
            bound = ""
            if key in flops and mm:
                f, precision = flops[key]
                bound = f"{f / 1e9:>13.3f}{f * rate / k / (statistics.median(mm[precision]) * 1e9):>11.0%}"
            print(f"{name:<20}{key:<20}{rate:>13.1f}{''.join(cells)}{bound}")
        if mm:
            print(
                f"{name:<20}torch.mm 256x256x256 over the rounds (median): {statistics.median(mm['float32']):.0f} "
                "GFLOP/s float32; 'of mm rate' is a contender's update FLOPs per second over it"
            )
        for key in untimed:
            print(f"{name:<20}{key:<20}no bfloat16 matmuls on this {args.device}: not timed")
        if "sbx-sac" not in contenders:
            why = "Gymnasium tasks only" if args.sbx_python else "no --sbx-python"
            print(f"{name:<20}{'sbx-sac':<20}not timed ({why})")


if __name__ == "__main__":
    main()
