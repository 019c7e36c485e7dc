"""Does `torch.compile` speed up the update here? Eager against compiled networks, one process.

    python benchmarks/compile_check.py [--updates 200] [--rounds 5]

Compiles the policy's and both critics' forward passes (the backward follows via
AOTAutograd), then alternates eager and compiled rounds of SSPG updates on
gym:Walker2d-v5 data and prints the best round of each. Compilation time is
reported separately and not counted.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import agents  # noqa: E402
import environments  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.manual_seed(0)
    env = environments.make("gym:Walker2d-v5", seed=0)
    agent = agents.make_agent({"name": "sspg"}, env, start_steps=2000)
    agents.EnvironmentLoop(env, agent, should_update=False).run(num_steps=2000)
    eager = agent.learner
    compiled = copy.deepcopy(eager)
    start = time.perf_counter()
    for module in (compiled.policy, compiled.critic, compiled.target_critic):
        module.forward = torch.compile(module.forward)
    for _ in range(3):
        compiled.step()
    compile_s = time.perf_counter() - start
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; compile + 3 updates: {compile_s:.1f} s")
    times = {"eager": [], "compiled": []}
    for _ in range(args.rounds):
        for name, learner in (("eager", eager), ("compiled", compiled)):
            start = time.perf_counter()
            for _ in range(args.updates):
                learner.step()
            times[name].append((time.perf_counter() - start) / args.updates * 1e3)
    best = {k: min(v) for k, v in times.items()}
    for name, ms in best.items():
        print(f"{name:<9} {ms:6.2f} ms/update")
    print(f"compiled / eager time: {best['compiled'] / best['eager']:.2f}")


if __name__ == "__main__":
    main()
