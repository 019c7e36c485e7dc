"""Speed and memory: the benchmarks' logs in `benchmarks/results/*.txt`, each with the command that printed it
(`benchmarks/record.sh` keeps command and output together) and what it shows.

Every figure is a line some benchmark printed; rerun a benchmark, then `python eval/make_results.py`.
"""

from __future__ import annotations

import os

from eval.results.page import RESULTS, Study

SECTIONS = [
    (
        "throughput_float32",
        "Speed in float32 with the compiled update (the float32 speed issue's bars: one seed at 2x SB3 SAC and "
        "1.3x sbx SAC, five seeds as a group at 2x one seed)",
        "bash benchmarks/record.sh throughput_float32 python benchmarks/throughput.py --rounds 12 "
        "--sbx-python /tmp/sbx/bin/python",
        "On a 2-core Xeon (Ice Lake, AVX-512, no AMX), one run on a quiet machine. The update is one compiled "
        "graph by default now (`agents/compiled.py`; `K1-float32-eager` is the update as it was): one float32 "
        "seed trains 1.6x its eager steps per second and **2.32x (Walker2d-v5) and 2.28x (walker-walk) SB3 "
        "SAC's**: that bar is met. Against sbx (SB3 in JAX, timed from its own venv, Walker2d-v5 only, its JAX "
        "compile outside the timing) it is **1.25x** [1.23, 1.27], short of the 1.3x bar. Five seeds as one "
        "group train **1.25x** the seed-steps per second of one seed, far from 2x: the compiled update gains more "
        "for one seed (1.6x) than for five (that it took away the per-op overhead a group used to share is a "
        "reading, not a tested cause). The update is 0.65 GFLOP (FLOP counter: matmuls of forwards and "
        "backwards); one compiled seed runs its matmuls at 37% of `torch.mm`'s rate over a whole "
        "training step, five seeds at 48%: the rest is the "
        "simulator, acting, replay and the memory-bound passes between the matmuls. The eager update at one "
        "seed reached 24%. sbx installs with `python3 -m venv /tmp/sbx && /tmp/sbx/bin/pip install "
        'sbx-rl==0.28.0 "gymnasium[mujoco]"`.',
    ),
    (
        "update_speed_graph",
        "The compiled update against the eager one (the update alone, one thread, as a campaign cell runs)",
        "bash benchmarks/record.sh update_speed_graph python benchmarks/update_speed.py --groups 1:float32 "
        "1:float32:graph 1:float32:cpp 5:float32 5:float32:graph --threads 1 --rounds 10",
        "`:graph` is the default update (`agents/compiled.py`): 1.60x the eager update for one seed, on one "
        "thread; five seeds as one group, compiled, 1.63x one eager seed per seed-update, so about one compiled "
        "seed's rate: on one thread the group no longer buys update speed. `:cpp` (inductor's C++ wrapper, which "
        "removes the Python between kernels) measured the same as the default within the interval, so it is "
        "not used. Kept: the compiled graph. Its "
        "arithmetic is the eager update's (`tests/test_compiled.py`: the same noise, the first update equal to "
        "float32 rounding, 300 updates of every learner within 1% in losses and 5% of the weights' movement).",
    ),
    (
        "throughput_seed_groups",
        "Seeds as a batch axis and bfloat16: aggregate seed-steps per second (the speed issue's bars: K=5 "
        "bfloat16 at 3x ours K=1 float32, K=1 at 2x SB3 SAC)",
        "bash benchmarks/record.sh throughput_seed_groups python benchmarks/throughput.py --rounds 20",
        "Neither bar is reached. K=5 bfloat16 trains 2.22x (Walker2d-v5) and 2.39x (walker-walk) the seed-steps "
        "per second of one float32 seed, up from 1.90x and 1.96x before the speed issue; K=1 is 1.45x and 1.46x "
        "SB3 SAC in float32, 1.60x and 1.61x in bfloat16 (was 1.58x and 1.53x in float32: the machine ran "
        "this benchmark about 1.8x faster than on the day of the old figures, SB3 47 then and 88 steps/s now, "
        "and SB3 gained more from it than we did; compare ratios within a run, not rates across days). What "
        "each lever gave, and why the rest of the way is not there on this "
        "CPU, is in the next sections. The CUDA path was not run: no GPU was lent to the speed issue. sbx "
        "(`sbx-rl`) is not on the package index this machine reaches, so it is not timed.",
    ),
    (
        "throughput_avx2",
        "The same on a CPU without bfloat16 matmuls (AMD EPYC, AVX2 only): float32",
        "bash benchmarks/record.sh throughput_avx2 python benchmarks/throughput.py --rounds 12",
        "The sections above ran on a 2-core Xeon with AMX; this one on the 2-core AMD EPYC a later session "
        "was given. There bfloat16 matmuls are emulated (1 against 162 GFLOP/s for float32's `torch.mm`), so "
        "`precision=bfloat16` is refused on it (`agents/precision.py`) and the bfloat16 groups are not timed. "
        "In float32, one seed trains 1.57x (Walker2d-v5) and 1.53x (walker-walk) SB3 SAC's steps per second, "
        "and five seeds as one group 1.42x and 1.35x the seed-steps per second of one seed: the ratios of the "
        "Xeon (1.45x, 1.46x; 1.34x, 1.32x) within about a tenth. The 2x bar over SB3 is not reached on "
        "either CPU.",
    ),
    (
        "update_speed_levers",
        "The speed issue's levers, one by one (the update alone, one thread, paired rounds in one process)",
        "bash benchmarks/record.sh update_speed_levers python benchmarks/update_speed.py --groups 1:float32 "
        "5:bfloat16 5:bfloat16:dotproduct 1:bfloat16 1:bfloat16:dotproduct --rounds 12",
        "Kept: the critics' one-unit output layer is a bmm under bfloat16 autocast (`agents/networks.py`). As a "
        "dot product (`:dotproduct`, what it was) the product promoted the bfloat16 activations to float32, a "
        "pass over them each way: K=5 bfloat16 goes from 2.14x to 2.48x one float32 seed in the same run, K=1 "
        "bfloat16 from 1.33x to 1.36x. In float32 the dot product stays for one seed, where it is faster "
        "(`matmul_forms` below: 23 against 40 us forward at E=2). Measured and dropped: (1) the whole MLP as "
        "one autograd node with its backward written out (commit 2c4e237, reverted in 5a64a72): slower than "
        "autograd's own graph in paired rounds at K=1 float32 and K=5 bfloat16 (scratch runs whose output was "
        "not kept, so no figure is given here); a page-fault saving it showed in isolation did not carry into "
        "the learner, whose allocator reuses its blocks. (2) bfloat16 "
        "weights cast once per optimizer step rather than per call: only the critic is used twice between two "
        "steps of its weights, one cast of ten per update (not timed); and the optimizer's fused kernel does not "
        "move the version counter a cached copy would be keyed on, so a stale copy could go unseen: not kept. "
        "(3) Policy metrics computed only when logged: a handful of small ops an update (timed in a scratch run "
        "at well under 1%, output not kept), and the finiteness guard reads them every step: not worth a lazy "
        "path. (4) `torch.compile`: next section but "
        "one. (5) The matmul form: the next section but two.",
    ),
    (
        "update_speed_groups",
        "The best group size per core (the update alone, one thread, K = 1, 2, 3, 5, 8, 10)",
        "bash benchmarks/record.sh update_speed_groups python benchmarks/update_speed.py --groups 1:float32 "
        "2:float32 3:float32 5:float32 8:float32 10:float32 1:bfloat16 2:bfloat16 3:bfloat16 5:bfloat16 "
        "8:bfloat16 10:bfloat16 --rounds 10 --updates 30",
        "In bfloat16 the rate per seed rises to K=5 and is flat after it (2.49x, 2.50x, 2.47x at K=5, 8, 10, "
        "intervals overlapping); in float32 it is flat from K=2 (1.13-1.18x). K=5 stays the sweeps' group: "
        "no larger group is faster per seed, and five seeds is a cell.",
    ),
    (
        "update_speed_compiled",
        "torch.compile (inductor, C++ on CPU) of the networks' forwards, at K = 1, 2, 3, 5, 8",
        "bash benchmarks/record.sh update_speed_compiled python benchmarks/update_speed.py --groups 1:float32 "
        "1:float32:compiled 1:bfloat16 1:bfloat16:compiled 2:bfloat16 2:bfloat16:compiled 3:bfloat16 "
        "3:bfloat16:compiled 5:bfloat16 5:bfloat16:compiled 8:bfloat16 8:bfloat16:compiled --rounds 6 --updates 30",
        "Slower at every K: 0.65x eager at K=1 float32; in bfloat16 0.70x at K=1 and 0.94-0.99x at K=2-8. The matmuls "
        "stay library calls and the fused elementwise kernels do not repay the compiled graph's own overhead at "
        "these sizes; compiling the whole update, both backward passes in it, fails in dynamo (the graph is cut "
        "at each `backward()`). Not used.",
    ),
    (
        "matmul_forms",
        "Which matmul form is fastest here, per shape and precision",
        "bash benchmarks/record.sh matmul_forms python benchmarks/matmul_forms.py",
        "One `bmm` over the members runs at `torch.mm`'s rate (float32 about 150 GFLOP/s a thread, bfloat16 "
        "850-900 with AMX); a loop of `mm` per member is slower in bfloat16 (536 GFLOP/s at E=10); the "
        "backward's transposed operands are best left as views (copying them contiguous halves the rate). So "
        "the issue's first lever is not one here: the bmm calls of the old profile were slow because of what "
        "surrounded them, not their form. The one-unit output layer: a dot product wins only in float32 at "
        "E=2, a bmm everywhere else; float32 groups (E=10) still take the dot product (slower there per the "
        "table, by an amount of their update not timed), left so because no sweep trains float32 groups.",
    ),
    (
        "cell_layout",
        "Laying seed groups on the cores: one group on both threads, or one group per core",
        "bash benchmarks/record.sh cell_layout python benchmarks/cell_layout.py --rounds 2",
        "Two rounds only (each is four minutes); both say one group per core, which is what a sweep does with "
        "cells of one thread, so `sweeps/dmc100k.py` runs its cells that way.",
    ),
    (
        "cell_layout_humanoid",
        "The same for Humanoid-v5 in float32, as `sweeps/gym100k.py` runs it",
        "bash benchmarks/record.sh cell_layout_humanoid python benchmarks/cell_layout.py --env gym:Humanoid-v5 "
        "--seeds 5 --steps 1000 --rounds 2 --precision float32",
        "On the AVX2 EPYC one process on both threads gives 0.92x what two one-thread processes give together, so a "
        "Humanoid cell alone at two threads runs about 1.8x as fast as beside another (about 14 steps a second): "
        "it finishes from 0 inside a session (about 2 h), which two at a time (about 7.6 steps a second a cell, "
        "3.7 h) does not.",
    ),
    (
        "seed_group_profile",
        "Where a seed group's training step goes (torch profiler, Walker2d-v5, K=5 float32 and bfloat16, K=1)",
        "bash benchmarks/record.sh seed_group_profile bash -c 'for p in float32 bfloat16; do python "
        "benchmarks/seed_group_profile.py --num-seeds 5 --precision $p --steps 200 --rows 14; done; python "
        "benchmarks/seed_group_profile.py --num-seeds 1 --steps 200 --rows 14'",
        "Absolute times here moved by 1.5x between runs minutes apart (a shared machine); the split and the "
        "operators' shares are what to read.",
    ),
    (
        "throughput",
        "Training throughput against Stable-Baselines3 SAC (the agents issue's bar: SSPG N=1 at 1.5x)",
        "bash benchmarks/record.sh throughput python benchmarks/throughput.py --rounds 72",
        "The interval is a 95% bootstrap interval for the median paired ratio. A 36-round run (the default; "
        "SSPG 1.56x on both tasks, intervals 1.49-1.61 and 1.49-1.63) and the earlier designs (contenders one "
        "after the other; then 300-step chunks over 12 rounds, which gave SSPG 1.48x-1.60x on Walker2d-v5 and "
        "1.41x-1.55x on walker-walk) are kept in `benchmarks/results/throughput_session_runs.txt`.",
    ),
    (
        "throughput_after_structure",
        "Training throughput after the restructure (agents own their configs, launch split, the finiteness guard)",
        "bash benchmarks/record.sh throughput_after_structure python benchmarks/throughput.py --rounds 72",
        "The throughput benchmark drives agents without `launch.training.train`'s hooks; the guard's cost is measured "
        "separately below.",
    ),
    (
        "guard_cost",
        "What the finiteness checks cost a training step (the guard's, and the door's on every reward and observation)",
        "bash benchmarks/record.sh guard_cost python benchmarks/guard_cost.py --rounds 60",
        "The door's check alone is 2.5 us, 0.04% of a step; the paired ratio of whole steps is within noise "
        "(a 40-round run just before this one gave 1.0101, 95% 1.0012-1.0171: paired 100-step rounds vary by "
        "about 1% on this shared machine).",
    ),
    (
        "throughput_repeat",
        "Training throughput, a second run of the same benchmark",
        "bash benchmarks/record.sh throughput_repeat python benchmarks/throughput.py --rounds 72",
    ),
    (
        "env_overhead",
        "Environment wrapper overhead",
        "bash benchmarks/record.sh env_overhead python benchmarks/env_overhead.py --steps 5000 --rounds 9",
    ),
    ("replay_memory", "Replay memory", "bash benchmarks/record.sh replay_memory python benchmarks/replay_memory.py"),
    (
        "compile_check",
        "Does torch.compile help the update here? (the first look, K=1 float32, two threads)",
        "bash benchmarks/record.sh compile_check python benchmarks/compile_check.py --updates 100 --rounds 5",
        "Measured again at K = 1 to 8, float32 and bfloat16, above (`update_speed_compiled`): slower at every K.",
    ),
    (
        "entropy_saturation",
        "SSPG's logged entropy H(s') by estimator",
        "bash benchmarks/record.sh entropy_saturation python benchmarks/entropy_saturation.py",
    ),
    (
        "render_speed",
        "Off-screen rendering speed",
        "bash benchmarks/record.sh render_speed python benchmarks/render_speed.py",
    ),
]


def _block(path: str) -> str:
    with open(path) as f:
        return "```\n" + f.read().rstrip() + "\n```\n"


def build() -> Study:
    parts = []
    for name, title, command, *note in SECTIONS:
        path = os.path.join(RESULTS, f"{name}.txt")
        if os.path.exists(path):
            parts += [f"## {title}\n", " ".join([f"Regenerate: `{command}`.", *note]) + "\n", _block(path)]
    return Study("speed", "Speed and memory", _headline(), "\n".join(parts))


def _headline(name: str = "throughput_float32") -> str:
    """The newest throughput log's rows of contenders (ratios against one float32 seed and against SB3's SAC)."""
    path = os.path.join(RESULTS, f"{name}.txt")
    if not os.path.exists(path):
        return "No throughput log yet.\n"
    with open(path) as f:
        lines = [line.rstrip() for line in f]
    rows = [line for line in lines if line.startswith(("task ", "gym:", "dmc:")) and "over the rounds" not in line]
    header = next((line for line in lines if line.startswith("# ")), "")
    return f"From `benchmarks/results/{name}.txt` ({header[2:]}):\n\n```\n" + "\n".join(rows) + "\n```\n"
