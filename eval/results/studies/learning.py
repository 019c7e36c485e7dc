"""Does it learn? Each agent's learning runs against the bars of the agents issue (`benchmarks/learn.py` runs them).

A bar is met when the mean over seeds of the evaluation return reaches the threshold at some
evaluation within the step budget, with at least 3 seeds.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from eval.plot import aggregate, find_runs, load_groups
from eval.results.page import RESULTS, ROOT, Study

# env -> (return threshold, step budget): the bars of the agents issue.
BARS = {"gym:InvertedPendulum-v5": (900.0, 20_000), "dmc:cartpole-swingup": (700.0, 50_000)}


def bars_table(root: str) -> str:
    groups = load_groups(find_runs([root]))
    lines = [
        "| env | agent | seeds | bar | first step at bar | best mean (step) | final mean ± sample std | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (env, agent), seeds in sorted(groups.items()):
        steps, mean, std = aggregate(seeds)
        threshold, budget = BARS.get(env, (float("inf"), int(steps[-1])))
        within = steps <= budget
        reached = np.flatnonzero(within & (mean >= threshold))
        first = str(steps[reached[0]]) if len(reached) else "-"
        best = int(np.argmax(np.where(within, mean, -np.inf)))
        met = "yes" if len(reached) and len(seeds) >= 3 else "no"
        lines.append(
            f"| {env} | {agent} | {len(seeds)} | {threshold:g} by {budget} | {first} | "
            f"{mean[best]:.1f} ({steps[best]}) | {mean[-1]:.1f} ± {std[-1]:.1f} | {met} |"
        )
    return "\n".join(lines) + "\n"


def plot_curves(root: str) -> None:
    """`eval/plot.py` on a results folder, run from the repository root with relative paths, since the
    `curves.md` it writes records its command: no machine's paths."""
    rel = os.path.relpath(root, ROOT)
    plot = [sys.executable, "eval/plot.py", rel, "--out", os.path.join(rel, "curves.png")]
    subprocess.run(plot, check=True, capture_output=True, cwd=ROOT)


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
    plot_curves(root)
    if first_at:
        text = f"{text} {_first_at(root, *first_at)}"
    curves = f"![learning curves](../../benchmarks/results/{name}/curves.png)\n"  # The page is in docs/results/.
    return [f"{heading}\n", f"{text}\n", bars_table(root), curves]


# The runs of the defaults a user runs: their folder leads the page and gives its headline.
FIELD = "learn_field"


def build() -> Study:
    parts: list[str] = []
    parts += _learning(
        FIELD,
        "## Does it learn?",
        "SSPG and SAC as shipped (alpha learned, the compiled update, float32) under the field's protocol, the "
        "default since the protocol issue: no update before the uniform-random phase ends (`agent.min_replay` "
        "unset is `start_steps`: 1000 random steps on InvertedPendulum-v5, 5000 on cartpole-swingup). 3 seeds "
        "trained as one group, one thread, on the AMD EPYC; lr 1e-3 for actor and critic, as every run below; "
        "deterministic evaluation (`tanh(mu)`, 5 episodes) on a separate environment. Regenerate: "
        "`bash benchmarks/run_learning_field.sh`, then this script. Logs: `benchmarks/results/learn_field/`; "
        "each run's resolved config is its `config.json`. Every bar is met by its mean. On cartpole-swingup "
        "SSPG's clears it by 12 with two of its three seeds below it at 50k (822, 691, 624), where SAC's three "
        "are 720, 826 and 755; under Algorithm 1's protocol (below) SSPG's were 737 ± 30. SSPG's cartpole "
        "run was stopped by SIGTERM at 10494 and 19808 and resumed from those checkpoints, one thread "
        "throughout.",
    )
    old_heading = "### Under Algorithm 1's protocol: updates from the first batch on" if parts else "## Does it learn?"
    parts += _learning(
        "learn",
        old_heading,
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
    body = "\n".join(parts).replace("## Does it learn?\n", "", 1)
    return Study("learning", "Does it learn? The agents against their bars", _headline(), body)


def _headline() -> str:
    """Which bars each agent meets, from the table of the defaults' runs (the oldest runs until they exist)."""
    for name in (FIELD, "learn"):
        root = os.path.join(RESULTS, name)
        if os.path.isdir(root):
            return bars_table(root)
    return "No learning runs yet.\n"


if __name__ == "__main__":
    root = sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/learn"
    print(f"<!-- Generated by: python -m eval.results.studies.learning {root} -->\n")
    print(bars_table(root), end="")
