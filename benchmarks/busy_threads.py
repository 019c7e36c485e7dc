"""One seed's training rate with torch's default threads and with one, alone and beside a CPU-bound process.

    python benchmarks/busy_threads.py [--rounds 2] [--out benchmarks/results/busy_threads.txt]

The README's first run (SSPG on dmc:walker-walk, 2000 random steps, compiled update) is cut to a window: its rate
is the training steps between the end of the episode at `FROM` and the one at `TO`, over the run's clock
(`wall_time` in train.csv), so start-up and the first update's compile are outside it. The four conditions run in
paired rounds, each round in a fresh random order, so a machine's drift falls on all four alike; the ratios are
read within a round. The load is one process spinning a float32 matmul at one thread (a CPU-bound neighbour: a
test run, another seed, another user's job). Its last line says which count `threads=0`, the default since
this measurement (launch/training/threads.py), takes in either case. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)  # The project's packages, for `launch.sweeping.machine.cpu`.
FROM, TO = 3000, 6000  # Episode ends (walker-walk's are 1000 steps): the window the rate is read over.
LOAD = "import torch\ntorch.set_num_threads(1)\nx = torch.randn(512, 512)\nwhile True:\n    x = (x @ x).tanh()\n"


def _torch_default() -> int:
    import torch

    return torch.get_num_threads()


@contextlib.contextmanager
def _neighbour(loaded: bool) -> Iterator[None]:
    """The CPU-bound neighbour running for the block's length when `loaded`, past its start-up; nothing otherwise."""
    if not loaded:
        yield
        return
    process = subprocess.Popen([sys.executable, "-c", LOAD])
    try:
        time.sleep(1.0)  # Past its torch import, holding its core.
        yield
    finally:
        process.kill()
        process.wait()


def _chosen(loaded: bool) -> int:
    """The count `threads=0` takes here, alone or beside the neighbour (launch/training/threads.py)."""
    import torch

    from launch.training import threads

    with _neighbour(loaded):
        return threads.choose(0, torch.get_num_threads())


def _rate(threads: int, loaded: bool, folder: str) -> float:
    """Steps a second over the window, for `threads` (0: torch's default) with or without a CPU-bound neighbour."""
    workdir = os.path.join(folder, f"t{threads}-{'busy' if loaded else 'alone'}-{time.time_ns()}")
    args = [sys.executable, "launch/run.py", "--config=configs/walker.py", f"--config.workdir={workdir}"]
    args += [f"--config.num_steps={TO}", "--config.start_steps=2000", "--config.eval_every=1000000"]
    count = threads or _torch_default()  # Named: `threads=0` now takes the cores free, not torch's count.
    args += [f"--config.threads={count}", "--config.progress=False", "--config.loggers=('csv',)"]
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    with _neighbour(loaded):
        subprocess.run(args, cwd=ROOT, env=env, check=True, capture_output=True, text=True)
    with open(os.path.join(workdir, "metrics", "train.csv")) as f:
        rows = {int(float(r["step"])): float(r["wall_time"]) for r in csv.DictReader(f)}
    return (TO - FROM) / (rows[TO] - rows[FROM])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--out", default=os.path.join(ROOT, "benchmarks", "results", "busy_threads.txt"))
    args = parser.parse_args()
    import torch

    from launch.sweeping.machine import cpu

    conditions = [(0, False), (1, False), (0, True), (1, True)]
    rates: dict[tuple[int, bool], list[float]] = {c: [] for c in conditions}
    lines = []
    with tempfile.TemporaryDirectory() as folder:
        for r in range(args.rounds):
            order = random.Random(r).sample(conditions, len(conditions))
            for threads, loaded in order:
                rate = _rate(threads, loaded, folder)
                rates[threads, loaded].append(rate)
                where = "beside a CPU-bound process" if loaded else "alone"
                lines.append(f"round {r}: threads={threads or 'default'} {where}: {rate:.1f} steps/s")
                print(lines[-1], flush=True)
    default_threads = torch.get_num_threads()
    head = [
        f"$ python benchmarks/busy_threads.py --rounds {args.rounds}",
        f"# {time.strftime('%Y-%m-%d')}, {cpu()}, torch {torch.__version__}; torch's default here: {default_threads} "
        f"threads. One seed of the README's first run (dmc:walker-walk, SSPG, compiled), steps {FROM}-{TO}.",
        "",
        "| | torch's default threads | one thread | default / one (median over rounds of the ratio) |",
        "|---|---|---|---|",
    ]
    for loaded in (False, True):
        d, o = rates[0, loaded], rates[1, loaded]
        ratio = statistics.median(a / b for a, b in zip(d, o))
        where = "beside a CPU-bound process" if loaded else "alone"
        head.append(f"| {where} | {statistics.median(d):.1f} | {statistics.median(o):.1f} | {ratio:.2f} |")
    alone = statistics.median(a / b for a, b in zip(rates[0, True], rates[0, False]))
    head.append("")
    head.append(f"The default under load keeps {alone:.2f} of its rate alone (median over rounds).")
    head.append(
        f"`threads=0` (the cores free at a run's start) takes {_chosen(False)} thread(s) alone and {_chosen(True)} "
        "beside the CPU-bound process."
    )
    text = "\n".join(head + ["", "Each trial:", *lines]) + "\n"
    with open(args.out, "w") as f:
        f.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
