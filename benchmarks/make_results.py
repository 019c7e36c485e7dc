"""Writes RESULTS.md from the benchmark logs in `benchmarks/results/`.

    python benchmarks/make_results.py

Every figure in RESULTS.md is a line some benchmark printed; each section shows
the command that printed it (`benchmarks/record.sh` keeps command and output
together). Rerun a benchmark, then this script, to refresh the page.
"""

from __future__ import annotations

import collections
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "benchmarks", "results")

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
        "for one seed (1.6x) than for five, so the group's old advantage, the per-op overhead it shared, is mostly "
        "gone. The update is 0.65 GFLOP (FLOP counter: matmuls of forwards and backwards); one compiled seed runs "
        "its matmuls at 37% of `torch.mm`'s rate over a whole training step, five seeds at 48%: the rest is the "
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


def _plot_curves(root: str) -> None:
    """`eval/plot.py` on a results folder, run from the repository root with relative paths, since the
    `curves.md` it writes records its command: no machine's paths."""
    rel = os.path.relpath(root, ROOT)
    plot = [sys.executable, "eval/plot.py", rel, "--out", os.path.join(rel, "curves.png")]
    subprocess.run(plot, check=True, capture_output=True, cwd=ROOT)


def _fidelity(root: str) -> list[str]:
    """The fidelity rerun: the paper's and the authors' SSPG beside our default, from the logs."""
    import numpy as np

    from benchmarks.fidelity_table import _train_stats, finished_runs, table
    from eval.plot import aggregate, load_groups

    _plot_curves(root)
    runs = finished_runs(root)
    groups, stats = load_groups(runs), _train_stats(runs)
    at_bound = {}
    for (_, label), entry in stats.items():
        at_bound.setdefault(label, []).extend(entry["at"])
    bound = "; ".join(f"{a}: {np.mean(v):.0%}" for a, v in sorted(at_bound.items()) if v)
    reading = []
    for env in sorted({e for e, _ in groups}):
        finals = {a: aggregate(seeds)[1][-1] for (e, a), seeds in groups.items() if e == env}
        best = max(finals, key=finals.get)
        others = ", ".join(f"{a} {v:.1f}" for a, v in sorted(finals.items()) if a != best)
        reading.append(f"on {env}, {best} ends highest ({finals[best]:.1f}; {others})")
    tasks = {"gym:InvertedPendulum-v5", "dmc:cartpole-swingup", "gym:Hopper-v5"}
    missing = sorted(tasks - {e for e, _ in groups})
    return [
        "## Fidelity: the paper's and the authors' SSPG, rerun under the authors' settings\n",
        "Four readings of SSPG, every setting as each ships (no learning-rate change, start_steps 10000, "
        "updates from the 257th transition): `sspg:official` (`--config=...:official`, the authors' code: "
        "closed-form entropy, their `-log_pi * Q.detach()` actor with `log(1 - tanh^2 + 1e-6)`, log-std "
        "clamped to [-20, 2]); `sspg:paper` (closed-form entropy, reparameterised eq. 14, eq. 15); `sspg` (our "
        "default then: the sample entropy of the tanh policy); `sspg:tanh-gaussian` (the default with the "
        "closed-form entropy and log-std squashed by tanh into [-5, 2], the `log_std_bound` switch). All four "
        "with alpha fixed at 0.2, as every SSPG was then (the default has learned alpha since; DMC-100k above). "
        "3 seeds each; "
        "deterministic evaluation (`tanh(mu)`, 5 episodes) on a separate environment, beside the paper's own "
        "metric, the return of the last training episode. Log-std is the batch mean at the end and the fraction "
        "of dimensions at the upper bound 2. Regenerate: `bash benchmarks/run_fidelity.sh` (a finished seed is "
        "skipped), then this script. Logs: `benchmarks/results/fidelity/`.\n",
        table(root),
        "Reading, from the table: "
        + "; ".join(reading)
        + ". "
        + f"Fraction of log-std dimensions at the upper bound at the end, over every task and seed: {bound}. "
        + _against_default(groups)
        + (f" Not yet run: {', '.join(missing)} (the campaign continues from these logs)." if missing else "")
        + "\n",
        "![fidelity curves](benchmarks/results/fidelity/curves.png)\n",
    ]


DMC100K = ("dmc100k", "dmc100k_official")  # The two sweeps' --dir under benchmarks/results/.
DMC100K_FLAGS = ["--reference", "benchmarks/dmc100k_reference.json", "--baseline", "sac", "--steps", "100000"]
DMC100K_OUT = "benchmarks/results/dmc100k/results"
GYM_REFERENCE = "benchmarks/gym300k_reference.json"  # SimbaV2 SAC (100k, 300k), jaxrl and SB3 SAC (100k), Table 1.
GYM_BUDGETS = {"gym100k": [100_000], "gym300k": [100_000, 300_000]}  # Each sweep's tables; its last is its own.


def _gym_flags(name: str) -> list[str]:
    return ["--reference", GYM_REFERENCE, "--baseline", "sac", "--steps", *map(str, GYM_BUDGETS[name])]


def _gym_out(name: str) -> str:
    return f"benchmarks/results/{name}/results"


def _table_command(names: tuple[str, ...], flags: list[str], out: str) -> str:
    return " ".join(["python eval/table.py", *(f"benchmarks/results/{n}" for n in names), *flags, "--out", out])


DMC100K_TABLE = _table_command(DMC100K, DMC100K_FLAGS, DMC100K_OUT)


def cells_status(cells) -> str:
    """How many of a sweep's cells are finished, and in which precisions they ran (a line)."""
    from launch.sweeping.grid import finished, saved_precision

    done = [cell for cell in cells if finished(cell) is not None]
    seeds = sorted({len(cell.seeds) for cell in cells})
    what = f"{' or '.join(map(str, seeds))} seed{'s' if seeds != [1] else ''}"
    kinds = collections.Counter(saved_precision(cell.workdir) or "an unknown precision" for cell in done)
    precisions = ", ".join(f"{n} in {p}" for p, n in sorted(kinds.items(), key=lambda item: (-item[1], item[0])))
    return f"Cells finished: {len(done)} of {len(cells)} (a cell is one task x arm x {what}" + (
        f"; {precisions}).\n" if precisions else ").\n"
    )


def _sweep_tables(names: tuple[str, ...], flags: list[str], out: str) -> tuple[str, str | None, list[str]]:
    """How far the sweeps `sweeps/<name>.py` are (their cells under benchmarks/results/<name>), and
    `eval/table.py`'s page of them: `(status, page, dirs)`, the page None (and said why in the status)
    while there is none."""
    from launch.sweeping.grid import expand, load_python_file

    cells = []
    for name in names:
        sweep = load_python_file(f"sweeps/{name}.py", "sweep file", f"sweeps/{name}.py").get_config()
        cells += expand(sweep, os.path.join(RESULTS, name), check=False)  # Runnable here or not.
    status = cells_status(cells)
    dirs = [os.path.join(RESULTS, n) for n in names if os.path.isdir(os.path.join(RESULTS, n))]
    rel = [os.path.relpath(d, ROOT) for d in dirs]  # The page records its command: no machine's paths.
    table = [sys.executable, os.path.join(ROOT, "eval", "table.py"), *rel, *flags, "--out", out]
    ran = subprocess.run(table, cwd=ROOT, capture_output=True, text=True) if dirs else None
    if ran is None or ran.returncode != 0:
        why = ran.stderr.strip().splitlines()[-1] if ran else "no sweep folder yet"
        return status + f"There is no table yet ({why}).\n", None, dirs
    with open(os.path.join(ROOT, out + ".md")) as f:
        page = f.read().split("-->", 1)[-1].strip()
    return status, page.replace("### ", "#### ") + "\n", dirs


def _dmc100k() -> list[str]:
    """The DMC-100k table, from the sweeps' logs: how far the campaign is, and eval/table.py's page."""
    from benchmarks.learner_stats import learner_stats

    heading = (
        "## DMC-100k: SSPG against SAC, each with a learned and a fixed temperature, and the authors' SSPG "
        "(6 tasks x 5 seeds, 100k steps)\n"
    )
    protocol = (
        "The state-based DMC-100k protocol: `sweeps/dmc100k.py`, four arms with no per-task tuning, seeds 0-4 "
        "trained as one group per cell (the first round's cells in bfloat16 on a Xeon with AMX, the later ones in "
        "float32, which every cell still to run pins: the count of cells below says how many ran in each, and each "
        "table's precision column says which a row ran in; `sac-float32`, SAC again in "
        "float32 on cartpole-swingup, measures what the precision alone does: its verdict closes the "
        "temperature study below): `sspg` (the default: alpha learned from 1.0 toward -|A| on "
        "`H(.|s')`), `sspg-fixed` (alpha fixed at 0.2, the paper's and the authors' setting; these are the first "
        "round's `sspg` cells, run when the default was fixed, relabelled), `sac` (alpha learned from 1.0 toward "
        "-|A|, as shipped) and `sac-fixed` (SAC with alpha fixed at 0.2); and `sweeps/dmc100k_official.py` "
        "(`sspg:official`, the authors' exact settings, float32, on cartpole-swingup and walker-walk). "
        "Deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k steps on a separate "
        "environment. Intervals are 95% stratified-bootstrap intervals over seeds (rliable); the difference "
        "column is each arm's mean minus SAC's with a 95% percentile-bootstrap interval, seeds resampled "
        "within each arm (with 5 seeds such intervals are narrower than they should be: read them as a "
        "guide). Published SAC figures are CURL's Table 1, pytorch_sac's CSV and TD-MPC2's SAC baseline CSVs "
        "(`benchmarks/dmc100k_reference.json`, from the anchors); the reading under the table says where our "
        "SAC stands against them, since a win over a weaker SAC than the published one says less. Run: "
        "`python launch/sweep.py --sweep=sweeps/dmc100k.py --dir=benchmarks/results/dmc100k` and "
        "`python launch/sweep.py --sweep=sweeps/dmc100k_official.py --dir=benchmarks/results/dmc100k_official` "
        f"(finished cells are skipped); regenerate the table and figure: `{DMC100K_TABLE}`, and this page "
        "(the temperature study's table below included): `python benchmarks/make_results.py`.\n"
    )
    status, page, dirs = _sweep_tables(DMC100K, DMC100K_FLAGS, DMC100K_OUT)
    if page is None:
        return [heading, protocol, status]
    figure = "![DMC-100k curves](benchmarks/results/dmc100k/results.png)\n"
    return [
        heading,
        protocol,
        status,
        page,
        figure,
        _temperature(dirs),
        _learners(learner_stats(dirs, 100_000), 100_000),
    ]


def _gym(name: str) -> list[str]:
    """A Gymnasium table (the paper's claim) at its sweep's budget, from its logs, as DMC-100k's."""
    from benchmarks.gym_claim import (
        SSPG_ARMS,
        aggregate_claim,
        behind_reasons,
        claim,
        default_against_paper,
        last_training_returns,
        training_reading,
        training_table,
    )
    from benchmarks.learner_stats import learner_stats
    from eval.plot import agent_label, find_runs, load_groups
    from eval.table import load_reference
    from launch.sweeping.grid import load_python_file

    steps = GYM_BUDGETS[name][-1]
    budget = f"{steps // 1000}k"
    flags, out = _gym_flags(name), _gym_out(name)
    sweep = load_python_file(f"sweeps/{name}.py", "sweep file").get_config()
    per_cell = sweep.get("seeds_per_cell", 1)
    heading = f"## Gymnasium MuJoCo v5: the paper's claim, SSPG against SAC (4 tasks x 5 seeds, {budget} steps)\n"
    early = (
        " At 100k steps this tests the claim early in training only: the paper's curves run past 300k."
        if steps == 100_000
        else ""
    )
    protocol = (
        'The paper claims SSPG "performs comparably or outperforms SAC in all environments" of Gym MuJoCo '
        f"(v2, training returns of five seeds, no intervals). The protocol: `sweeps/{name}.py`, Hopper, "
        "Walker2d, HalfCheetah and Ant v5, three arms with no per-task tuning: `sspg` (the default: alpha "
        "learned toward -|A| on `H(.|s')`), `sspg-fixed` (alpha fixed at 0.2, the paper's and the authors' "
        f"setting, made for Gym's reward scale) and `sac` (as shipped); seeds 0-4, {per_cell} to a cell, "
        f"float32, {budget} steps; deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k steps on a "
        f"separate environment.{early} Intervals as DMC-100k's. Published SAC figures, and the aggregate's "
        "normalising scores, are SimbaV2's SAC baseline at the same budgets on Gym **v4** "
        f"(`{GYM_REFERENCE}`); beside them at 100k, jaxrl's SAC curves on Gym **v2** (10 seeds) and a measured "
        "point, not a published one: Stable-Baselines3's SAC on v5, one seed, placed among our seeds rather than "
        "held against our mean. Both take 10k random steps first, as ours, but make no update during them, where "
        "ours (as the authors' code) update from step 257. "
        f"Run: `python launch/sweep.py --sweep=sweeps/{name}.py "
        f"--dir=benchmarks/results/{name}` (finished cells are skipped); regenerate the table and figure: "
        f"`{_table_command((name,), flags, out)}`, and this page: `python benchmarks/make_results.py`.\n"
    )
    status, page, dirs = _sweep_tables((name,), flags, out)
    if page is None:
        return [heading, protocol, status]
    groups = load_groups(find_runs(dirs))
    stats = learner_stats(dirs, steps)
    reading = (
        f"The paper's claim, by the same intervals on evaluation returns at {budget} steps (its own metric, "
        "the last training episode, is read below): "
        + (claim(groups, steps, len(sweep.envs)) or "no arm has a verdict yet.")
    )
    reference = load_reference(os.path.join(ROOT, GYM_REFERENCE))
    overall = aggregate_claim(groups, steps, reference.normalise, len(sweep.envs))
    if overall:
        reading += " " + overall
    reasons = behind_reasons(groups, stats, steps)
    if reasons:
        reading += (
            "\n\nWhere an arm is behind, what its learner logs at the last training episode (means over seeds): "
            + reasons
        )
    against_paper = default_against_paper(groups, stats, steps)
    if against_paper:
        reading += "\n\n" + against_paper
    paper = reference.training
    returns = last_training_returns(find_runs(dirs), steps, agent_label)
    arms = [a for a in (*SSPG_ARMS, "sac") if any(a in v for v in returns.values())]
    training = (
        "### The paper's metric: the return of the last training episode\n\n"
        f"Each seed's last training episode ending by {budget} steps (train.csv; mean ± std over seeds, their "
        "number in brackets), beside the paper's Table 1. The paper's figures are Gym **v2** at a budget it does "
        f"not state (its curves run past 300k), so they say where ours stand, not who wins.\n\n"
        + training_table(returns, paper[0] if paper else None, arms)
    )
    said = training_reading(returns, groups, stats, steps, len(sweep.envs))
    if said:
        training += "\n" + said + "\n"
    figure = f"![Gymnasium curves](benchmarks/results/{name}/results.png)\n"
    return [heading, protocol, status, page, figure, reading + "\n", training, _learners(stats, steps)]


def _temperature(dirs: list[str], step: int = 100_000) -> str:
    """The 2x2 temperature study's table and reading (`benchmarks/temperature_study.py`)."""
    from benchmarks.temperature_study import study
    from eval.plot import find_runs, load_groups

    return (
        "### The temperature study: is SSPG ahead of SAC with the same kind of temperature?\n\n"
        "Each column is a difference of mean returns at 100k steps with its 95% bootstrap interval (seeds "
        "resampled within each arm); the last row divides returns by 1000, the most a DMC episode scores, "
        "and averages over tasks. (c) is the gain of the learned temperature over the fixed one, against "
        "round 2's gap (sac minus sspg-fixed): the share of that gap it closes, where there was one.\n\n"
        + study(load_groups(find_runs(dirs)), step)
    )


def _learners(stats, step: int) -> str:
    """What each agent's learner reports at `step` (`learner_stats`), beside the entropy of a uniform policy.

    A policy whose entropy stays at the uniform maximum (A x log 2 on [-1, 1]^A) has not left random
    actions: with a fixed alpha of 0.2, `alpha * H` per step is then of the order of a DMC step's reward.
    """
    import math

    if not stats:
        return ""
    lines = [
        f"What the learners report at the last training episode before {step} steps (train.csv, mean over "
        "seeds); the uniform policy's entropy on [-1, 1]^A is A log 2; `log-std at bound` is the share of "
        "pre-tanh log-std entries at their upper clamp, `max abs mu` the largest pre-tanh mean; `target` is "
        "the entropy a learned alpha is tuned toward (-|A| unless set; `-` for a fixed alpha), and `above "
        "target` the entropy minus it (SSPG's is `H(.|s')`, SAC's the current state's):\n",
        "| task | agent | seeds | alpha | entropy | target | above target | uniform entropy | below uniform | "
        "log-std at bound | max abs mu | Q |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    near_uniform, gaussian = [], sorted({agent for (_, agent), st in stats.items() if st.gaussian})
    for (env, agent), st in sorted(stats.items()):
        below = "-"
        if not st.gaussian:
            gap = st.uniform_entropy - st.entropy  # In nats; a differential entropy can be negative, so no ratio.
            below = f"{gap:.2f}"
            if gap <= 0.05 * st.uniform_entropy:
                near_uniform.append(f"{agent} on {env.removeprefix('dmc:')} ({gap:.2f} nats below)")
        extra = " | ".join(
            "-" if math.isnan(v) else f"{v:{f}}" for v, f in ((st.log_std_at_max, ".2f"), (st.mu_abs_max, ".3g"))
        )
        target, above = "-", "-"
        if st.target is not None:
            target, above = f"{st.target:g}", f"{st.entropy - st.target:+.2f}"
        lines.append(
            f"| {env} | {agent} | {st.seeds} | {st.alpha:.3g} | {st.entropy:.2f} | {target} | {above} | "
            f"{st.uniform_entropy:.2f} | {below} | {extra} | {st.q:.1f} |"
        )
    where = "; ".join(near_uniform) or "none"
    lines.append(
        "\nPolicies within 5% of the uniform entropy at that point, so still acting close to uniformly at "
        f"random in training: {where}.\n"
    )
    if gaussian:
        lines.append(
            f"{', '.join(gaussian)} reports the entropy of its pre-tanh Gaussian "
            '(`agent.entropy_estimator="gaussian"`, the authors\' choice), which A log 2 does not bound, so '
            "no gap is given.\n"
        )
    return "\n".join(lines)


def _against_default(groups) -> str:
    """Where each closed-form reading ends against the default, task by task, from the final eval means."""
    from eval.plot import aggregate

    parts = []
    for env in sorted({e for e, _ in groups}):
        if (env, "sspg") not in groups:
            continue
        _, mean, std = aggregate(groups[env, "sspg"])
        default, spread = mean[-1], std[-1]
        words = {"above": [], "below": []}
        for a in sorted(a for e, a in groups if e == env and a != "sspg"):
            _, m, sd = aggregate(groups[env, a])
            close = abs(m[-1] - default) < max(sd[-1], spread)  # Within a seed-to-seed std of each other.
            words["above" if m[-1] > default else "below"].append(a + (" (within a std)" if close else ""))
        said = "; ".join(f"{k} it {', '.join(v)}" for k, v in words.items() if v)
        parts.append(f"on {env} (default {default:.1f}) {said}")
    return (
        "Against our default, by the final evaluation mean over seeds: " + "; ".join(parts) + ". Where the official "
        "and paper readings end below the default, the published code's and the paper's settings do not reproduce "
        "the paper's results here; where they end above it, the closed form learns on that task, and where the gap is "
        "within a standard deviation over seeds, 3 seeds cannot order them."
    )


def _first_at(root: str, env: str, agent: str, threshold: float) -> str:
    """A sentence: the first evaluation step at which the mean over seeds reaches `threshold`, and the last."""
    from eval.plot import aggregate, find_runs, load_groups

    seeds = load_groups(find_runs([root])).get((env, agent), [])
    steps, means, _ = aggregate(seeds)
    if not len(steps):
        return ""
    first = next((t for t, m in zip(steps, means) if m >= threshold), None)
    reached = f"first reaches {threshold:g} at {first} steps" if first else f"does not reach {threshold:g}"
    return f"On {env} the mean of its {len(seeds)} seeds {reached}, and ends at {means[-1]:.0f} at {steps[-1]} steps."


def _learning(name: str, heading: str, text: str, first_at: tuple | None = None) -> list[str]:
    """A learning section: its curves drawn from `benchmarks/results/<name>/`, its table against the bars;
    `first_at=(env, agent, threshold)` adds the sentence of `_first_at` to the text."""
    root = os.path.join(RESULTS, name)
    if not os.path.isdir(root):
        return []
    from benchmarks.learn_table import table

    _plot_curves(root)
    if first_at:
        text = f"{text} {_first_at(root, *first_at)}"
    return [f"{heading}\n", f"{text}\n", table(root), f"![learning curves](benchmarks/results/{name}/curves.png)\n"]


def main() -> None:
    sys.path.insert(0, ROOT)
    parts = [
        "# Results\n",
        "<!-- Generated by `python benchmarks/make_results.py` from benchmarks/results/; do not edit. -->\n",
        "Measured on the machines the project is developed on (2 CPU cores, shared, no GPU): a Xeon with AMX "
        "(bfloat16 matmuls) for the logs up to 2026-12-15, an AMD EPYC with AVX2 only (no bfloat16 matmuls) "
        "where a section says so; from 2026-12-17 each log's header names its CPU. Speeds are ratios against "
        "a baseline measured in the same run; absolute rates vary with the machine and its other load.\n",
    ]
    parts += _learning(
        "learn",
        "## Does it learn?",
        "SSPG with its defaults at the time (the sample entropy of the tanh policy, eq. 15, reparameterised "
        "eq. 14, N = 1, alpha fixed at 0.2; the default now learns alpha) and SAC (learned alpha), 3 seeds "
        "each, deterministic evaluation (`tanh(mu)`, "
        "5 episodes) on a separate environment. Both use lr 1e-3 for actor and critic; all else is the "
        "default. Regenerate: `bash benchmarks/run_learning.sh` (or one group: "
        "`bash benchmarks/run_learning.sh sspg` took 22 minutes on 2 cores), then this script. "
        "Logs: `benchmarks/results/learn/`; each run's resolved config is its `config.json`. "
        "SSPG's runs are from commit 48adb7f; SAC's and the closed-form runs below from 46773e5, before "
        "the update's speed changes (the critics' output layer as a dot product, LeanAdam), which "
        "change floating-point rounding only.",
    )
    parts += _learning(
        "learn_sspg_gaussian_entropy",
        "### SSPG with the closed-form entropy of the pre-tanh Gaussian",
        "The same runs with `agent.entropy_estimator='gaussian'` (section 6.1's "
        "`0.5 * sum log(2 pi e sigma^2)`, the authors' code's choice; one seed on cartpole-swingup). "
        "The closed form grows without bound in sigma while the tanh policy's entropy cannot, so "
        "`alpha * H(s')` drives log-std to its clamp (`benchmarks/results/entropy_saturation.txt`) "
        "and the training policy stays at its widest. "
        "Logs: `benchmarks/results/learn_sspg_gaussian_entropy/`.",
    )
    parts += _learning(
        "learn_bf16",
        "### The same bars with bfloat16, three seeds trained as one group",
        "SSPG's runs above (and SAC's on InvertedPendulum-v5) repeated with `precision=bfloat16` (the update's "
        "matmuls under bfloat16 autocast) and the three seeds as one process (`num_seeds=3`), all else as above. "
        "Regenerate: "
        "`python benchmarks/learn.py --env gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 "
        "--eval-every 2000 --agent sspg --seeds 0 1 2 --set actor_lr=1e-3 critic_lr=1e-3 --group "
        "--precision bfloat16 --out benchmarks/results/learn_bf16` and the same with `--env "
        "dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500` (and `--agent sac` for SAC). "
        "Logs: `benchmarks/results/learn_bf16/`.",
    )
    parts += _learning(
        "learn_compiled",
        "### The same bars with the compiled update (the default since the float32 speed issue)",
        "SSPG's and SAC's runs above repeated with the update compiled as one graph (`agents/compiled.py`, "
        "`compile=True`, the default), float32, the three seeds as one group, one thread per group, on the Xeon "
        "(Ice Lake). Every bar still holds: InvertedPendulum-v5 1000 from 6k (SSPG) and 8k (SAC) steps; "
        "cartpole-swingup 801 ± 11 (SSPG) and 839 ± 28 (SAC) at 50k, first at the bar at 37.5k and 32.5k (the "
        "eager float32 runs above: 737 and 793, first at 50k and 40k; the same seeds, but the compiled update "
        "rounds differently, so the runs part after the first updates and their returns are two samples, not a "
        "measure of the compiler). "
        "Regenerate: `bash benchmarks/run_learning_compiled.sh`. Logs: `benchmarks/results/learn_compiled/`.",
    )
    td3_bar = ("dmc:cartpole-swingup", "td3", 700.0)
    parts += _learning(
        "learn_td3",
        "### TD3, the third agent, against the same bars",
        "TD3 (`agents/td3/`) with Fujimoto et al.'s defaults (target smoothing 0.2 clipped at 0.5, policy and "
        "targets every 2 updates, twin critics) but for its exploration noise, 0.2 where theirs is 0.1: a labelled "
        "departure (`agents/td3/config.py`; `configs/<task>.py:td3-fujimoto` runs theirs), taken because with "
        "0.1 it missed the cartpole-swingup bar (next section). 0.2 was the one other value tried, on six seeds. "
        "lr 1e-3 for actor and critic as the runs above, all else default, 3 seeds trained as one group, float32, "
        "one thread per group, on the AMD EPYC. Regenerate: `python benchmarks/learn.py --env "
        "gym:InvertedPendulum-v5 --steps 20000 --start-steps 1000 --eval-every 2000 --agent td3 --seeds 0 1 2 "
        "--set actor_lr=1e-3 critic_lr=1e-3 --group --out benchmarks/results/learn_td3` and the same with "
        "`--env dmc:cartpole-swingup --steps 50000 --start-steps 5000 --eval-every 2500`, for `--seeds 0 1 2` "
        "and `--seeds 3 4 5`. Logs: `benchmarks/results/learn_td3/`. SAC's and SSPG's first steps at the bar: "
        'the table under "Does it learn?".',
        first_at=td3_bar,
    )
    parts += _learning(
        "learn_td3_fujimoto",
        "#### TD3 as published (`td3-fujimoto`: exploration noise 0.1)",
        "The same commands, run before the default changed, with Fujimoto et al.'s exploration noise 0.1 (each "
        "run's `config.json` says `td3` with `exploration_noise: 0.1`; `--agent td3-fujimoto` reruns them). Seeds "
        "0-2 ran on the Xeon, 3-5 on the AMD EPYC: float32, so only rounding differs. Logs: "
        "`benchmarks/results/learn_td3_fujimoto/`. The bar is 700 by 50000 steps, as SAC's and SSPG's.",
        first_at=td3_bar,
    )
    parts += _learning(
        "learn_td3_fujimoto_100k",
        "#### TD3 as published on cartpole-swingup past the bar's budget",
        "Seeds 3-5 of the runs above resumed from their 50k checkpoints to 100k steps (the same command with "
        "`--seeds 3 4 5 --steps 100000 --out benchmarks/results/learn_td3_fujimoto_100k`, float32, the AMD EPYC). "
        "Logs: `benchmarks/results/learn_td3_fujimoto_100k/`. The table holds them to the bar's budget; the next "
        "sentence does not.",
        first_at=td3_bar,
    )
    parts += _dmc100k()
    parts += _gym("gym100k")
    parts += _gym("gym300k")
    fidelity = os.path.join(RESULTS, "fidelity")
    if os.path.isdir(fidelity):
        parts += _fidelity(fidelity)
    for name, title, command, *note in SECTIONS:
        path = os.path.join(RESULTS, f"{name}.txt")
        if os.path.exists(path):
            parts += [f"## {title}\n", " ".join([f"Regenerate: `{command}`.", *note]) + "\n", _block(path)]
    with open(os.path.join(ROOT, "RESULTS.md"), "w") as f:
        f.write("\n".join(parts))
    print("Wrote RESULTS.md")


if __name__ == "__main__":
    main()
