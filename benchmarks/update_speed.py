"""The learner's update alone, per seed group and precision: seed-updates per second, paired rounds.

    python benchmarks/update_speed.py [--groups 1:float32 5:bfloat16] [--agent sspg]
        [--env gym:Walker2d-v5] [--threads 1] [--updates 50] [--rounds 12] [--device cpu] [--profile]

A contender is `K:precision`, optionally with variants and `@device` (`--device` unless
given: `1:float32:graph@cpu` times the CPU in the same rounds as a GPU): `:graph` (the whole update as
one compiled graph, `agents/compiled.py`: what runs train with unless `compile=False`),
`:cpp` (that graph with inductor's C++ wrapper, `cpp_wrapper`), `:cudagraphs` (that graph
replayed as a CUDA graph, on a GPU), `:compiled` (only the
networks' forwards under `torch.compile`, an earlier lever), `:dotproduct` (the critics' one-unit output layer as
the dot product it was before, which under bfloat16 autocast runs in float32).

Each contender `K:precision` is one learner of K seeds (the agent's defaults, batch 256,
256x256) whose replay holds `--warmup` random transitions; the contenders then take
turns, `--updates` timed updates each, for `--rounds` rounds. The figure is the median
over rounds of each round's paired ratio against the first contender, in seed-updates
per second (K updates of one seed each per learner step), with a 95% bootstrap interval
of that median; on a GPU each timing waits for the device (`benchmarks/timing.py`).
`--profile` prints, for each contender, the operators by self time.
The update is what an environment step costs beyond acting and the simulator
(`benchmarks/seed_group_profile.py` gives the split); `benchmarks/throughput.py` times
the whole step.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402
from agents import precision as precisions  # noqa: E402
from benchmarks.timing import elapsed  # noqa: E402


def build(
    agent: str, env_name: str, num_seeds: int, precision: str, warmup: int, compile: bool = False, device: str = "cpu"
):
    """A learner of `num_seeds` seeds with `warmup` random transitions per replay lane."""
    envs = [environments.make(env_name, seed=s) for s in range(num_seeds)]
    built = agents.make_agent(
        {"name": agent, "replay_size": max(warmup, 1000)},
        envs[0],
        seeds=tuple(range(num_seeds)),
        precision=precision,
        compile=compile,
        device=device,
    )
    agents.EnvironmentLoop(envs, built, should_update=False).run(num_steps=warmup)
    return built.learner


def dot_product_output(net: torch.nn.Module) -> None:
    """Gives an `EnsembleMLP` the one-unit output layer it had before (a dot product at any precision), for the A/B."""

    def forward(x: torch.Tensor) -> torch.Tensor:
        *hidden, (w_out, b_out) = net._layers
        for w, b in hidden:
            x = torch.relu_(torch.baddbmm(b, x, w))
        # Under bfloat16 autocast this promotes the activations to float32: the lever measured.
        return ((x * w_out.mT).sum(-1) + b_out[..., 0]).unsqueeze(-1).to(w_out.dtype)

    net.forward = forward


def steps(learner, updates: int) -> None:
    """`updates` updates of `learner`."""
    for _ in range(updates):
        learner.step()


def median_interval(ratios: list[float], resamples: int = 10_000) -> tuple[float, float]:
    """A 95% bootstrap interval of the median of `ratios` (resampling rounds)."""
    rng = np.random.default_rng(0)
    data = np.asarray(ratios)
    medians = np.median(rng.choice(data, (resamples, len(data))), axis=1)
    return float(np.quantile(medians, 0.025)), float(np.quantile(medians, 0.975))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--groups",
        nargs="+",
        default=["1:float32", "1:float32:graph"],
        help="K:precision[:graph|:cpp|:cudagraphs|:compiled][:dotproduct][@device]",
    )
    parser.add_argument("--agent", default="sspg")
    parser.add_argument("--env", default="gym:Walker2d-v5")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--warmup", type=int, default=2000)
    parser.add_argument("--updates", type=int, default=50, help="timed updates per contender per round")
    parser.add_argument("--rounds", type=int, default=12)
    parser.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N")
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    contenders = {}
    devices = {}
    for group in args.groups:
        spec, _, device = group.partition("@")
        device = device or args.device
        k, precision, *variant = spec.split(":")
        if precision == "bfloat16" and not precisions.bfloat16_supported(torch.device(device)):
            print(
                f"{group}: no bfloat16 matmuls on this {device}: not timed"
            )  # It would be refused (agents/precision.py).
            continue
        graph = bool({"graph", "cpp", "cudagraphs"} & set(variant))
        learner = build(args.agent, args.env, int(k), precision, args.warmup, compile=graph, device=device)
        devices[group] = device
        if "cpp" in variant:
            learner.compiled.options = {"cpp_wrapper": True}
        if "cudagraphs" in variant:
            learner.compiled.options = {"triton.cudagraphs": True}
        if "dotproduct" in variant:  # The critics' output layer before bfloat16 used a bmm for it.
            for critic in (learner.critic, learner.target_critic):
                dot_product_output(critic.net)
        if "compiled" in variant:  # The networks' forwards; the backward follows via AOTAutograd.
            for module in (learner.policy, learner.critic, learner.target_critic):
                module.forward = torch.compile(module.forward)
        contenders[group] = (int(k), learner)
    for _, learner in contenders.values():
        for _ in range(5):  # First-call costs (allocations, the optimizers' state) are not timed.
            learner.step()
    rates: dict[str, list[float]] = {g: [] for g in contenders}
    names = list(contenders)
    for r in range(args.rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:  # The order rotates.
            k, learner = contenders[name]
            seconds, _ = elapsed(devices[name], steps, learner, args.updates)
            rates[name].append(k * args.updates / seconds)
    base = names[0]
    print(
        f"torch {torch.__version__}, {args.device}, {args.threads} threads, {args.agent} on {args.env}, "
        f"{args.rounds} rounds of {args.updates} updates per contender"
    )
    print(f"{'contender':<22} {'ms/update':>10} {'seed-updates/s':>15} {'x ' + base:>12} {'95% interval':>14}")
    for name in names:
        k = contenders[name][0]
        ratios = [a / b for a, b in zip(rates[name], rates[base])]
        lo, hi = median_interval(ratios)
        rate = statistics.median(rates[name])
        print(f"{name:<22} {k / rate * 1e3:10.2f} {rate:15.1f} {statistics.median(ratios):11.2f}x {lo:6.2f}-{hi:.2f}")
    if args.profile:
        from torch.profiler import ProfilerActivity, profile

        activities = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if args.device.startswith("cuda") else [])
        for name, (_, learner) in contenders.items():
            with profile(activities=activities) as prof:
                for _ in range(args.updates):
                    learner.step()
            print(f"\n{name}, {args.updates} updates")
            print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=18))


if __name__ == "__main__":
    main()
