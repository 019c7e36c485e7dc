"""How to lay a campaign's seed groups on the cores: one group on every thread, or one group per core.

    python benchmarks/cell_layout.py [--env dmc:cheetah-run] [--agent sspg] [--seeds 5] [--steps 2000] [--rounds 2]
        [--precision bfloat16]

Each layout trains `--seeds` seeds as one group (`benchmarks/learn.py --group`, in
`--precision`: bfloat16 as `sweeps/dmc100k.py` runs its cells, float32 as `sweeps/gym100k.py`)
for `--steps` steps: `one` is one process with every core's thread, `per-core` is one process
per core at once, 1 thread each (what a sweep does with cells of `threads=1`). A process's rate
is its seed-steps per second over the second half of its training episodes (from their wall
times; its last episode's own where it has fewer than 4, as DMC's 1000-step episodes give), so
start-up and the first episodes' compilation are left out; a layout's is the sum over its
processes. The layouts alternate for `--rounds` rounds; the ratio per-core / one is taken
round by round, since the machine's speed drifts. Per cell, `per-core` gives each of two cells
half its rate and `one` gives one cell all of its: a cell alone on both cores runs
`2 / (per-core / one)` times as fast as beside another.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from launch.loggers import read_rows  # noqa: E402

LEARN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "learn.py")


def _rate(args, out: str, threads: int, processes: int) -> float:
    """Seed-steps per second of `processes` groups trained at once, `threads` each."""
    seeds = [str(s) for s in range(args.seeds)]
    procs, dirs = [], []
    for p in range(processes):
        where = os.path.join(out, f"p{p}")
        command = [sys.executable, LEARN, "--env", args.env, "--agent", args.agent, "--steps", str(args.steps)]
        command += ["--start-steps", "1000", "--eval-every", str(args.steps), "--eval-episodes", "1"]
        command += ["--checkpoint-every", str(10 * args.steps), "--group", "--precision", args.precision]
        command += ["--seeds", *seeds, "--threads", str(threads), "--out", where]
        procs.append(subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
        dirs.append(where)
    total = 0.0
    for proc, where in zip(procs, dirs):
        _, err = proc.communicate()
        if proc.returncode != 0:
            sys.exit(f"error: a training process failed: {err.strip().splitlines()[-1] if err.strip() else '?'}")
        seed_dir = next(root for root, _, files in os.walk(where) if "train.csv" in files)
        _, rows = read_rows(os.path.join(seed_dir, "train.csv"))
        total += _process_rate(rows) * args.seeds
    return total


def _process_rate(rows: list[dict]) -> float:
    """Environment steps per second over the second half of a process's episodes (its last one's, under 4)."""
    if len(rows) < 4:
        return float(rows[-1]["steps_per_second"])
    first, last = rows[len(rows) // 2], rows[-1]
    return (float(last["step"]) - float(first["step"])) / (float(last["wall_time"]) - float(first["wall_time"]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="dmc:cheetah-run")
    parser.add_argument("--agent", default="sspg")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=2000, help="two DMC episodes: the second is timed")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--precision", default="bfloat16", choices=["bfloat16", "float32"])
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    print(
        f"{args.env} {args.agent}, groups of {args.seeds} seeds in {args.precision}, {cores} cores, {args.steps} steps"
    )
    print(f"{'round':>5}  {'one (seed-steps/s)':>19}  {'per-core (seed-steps/s)':>24}  per-core / one")
    ratios = []
    for r in range(args.rounds):
        with tempfile.TemporaryDirectory() as out:
            layouts = [("one", cores, 1), ("per-core", 1, cores)]
            if r % 2:
                layouts.reverse()
            rates = {name: _rate(args, os.path.join(out, name), t, p) for name, t, p in layouts}
        ratios.append(rates["per-core"] / rates["one"])
        print(f"{r:>5}  {rates['one']:>19.1f}  {rates['per-core']:>24.1f}  {ratios[-1]:.2f}x", flush=True)
    print(f"median per-core / one: {statistics.median(ratios):.2f}x over {len(ratios)} rounds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
