"""Fidelity: the paper's and the authors' SSPG rerun under the authors' settings, beside our default
(`bash benchmarks/run_fidelity.sh` runs them).

Per variant (3 seeds): the deterministic evaluation return at the last step (mean ± sample std over seeds)
and its best mean over evaluations; the paper's metric, the return of the last training episode
(Table 1 of the paper); the policy's log-std at the end (mean over the batch and dimensions, and the
fraction of dimensions at the upper bound 2), and the largest |mu| any update logged.
"""

from __future__ import annotations

import os

import numpy as np

from eval.plot import agent_label, aggregate, find_runs, load_groups
from eval.results.page import RESULTS, Study
from eval.results.studies.learning import plot_curves
from launch.loggers import read_rows
from launch.training.resolve import read_config_json

ORDER = ["sspg:official", "sspg:paper", "sspg", "sspg:tanh-gaussian"]


def finished_runs(root: str) -> list[str]:
    """The runs under `root` whose evaluations reach their `num_steps` (a run in progress is left out)."""
    done = []
    for run in find_runs([root]):
        config = read_config_json(run)
        _, rows = read_rows(os.path.join(run, "metrics", "eval.csv"))
        if config and rows and int(float(rows[-1]["step"])) >= config["num_steps"]:
            done.append(run)
    return done


def _train_stats(runs: list[str]) -> dict[tuple[str, str], dict[str, list[float]]]:
    stats: dict[tuple[str, str], dict[str, list[float]]] = {}
    for run in runs:
        config = read_config_json(run)
        _, rows = read_rows(os.path.join(run, "metrics", "train.csv"))
        if not rows:
            continue
        entry = stats.setdefault((config["env"], agent_label(config)), {"last": [], "log_std": [], "at": [], "mu": []})
        entry["last"].append(float(rows[-1]["episode_return"]))
        learned = [r for r in rows if r.get("log_std")]
        if learned:
            entry["log_std"].append(float(learned[-1]["log_std"]))
            entry["at"].append(float(learned[-1]["log_std_at_max"]))
            entry["mu"].append(max(float(r["mu_abs_max"]) for r in learned))
    return stats


def table(root: str) -> str:
    runs = finished_runs(root)
    groups, stats = load_groups(runs), _train_stats(runs)
    lines = [
        "| env | variant | seeds | steps | eval return at the end | best eval mean | last training episode "
        "| log-std at the end | at the bound | max abs(mu) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    key = lambda k: (k[0], ORDER.index(k[1]) if k[1] in ORDER else len(ORDER), k[1])
    for env, label in sorted(groups, key=key):
        seeds = groups[(env, label)]
        steps, mean, std = aggregate(seeds)
        s = stats.get((env, label), {})
        last = np.array(s.get("last", [np.nan]))
        cells = [
            env,
            label,
            str(len(seeds)),
            str(steps[-1]),
            f"{mean[-1]:.1f} ± {std[-1]:.1f}",
            f"{mean.max():.1f}",
            f"{last.mean():.1f} ± {last.std(ddof=1) if len(last) > 1 else 0.0:.1f}",
            f"{np.mean(s['log_std']):.2f}" if s.get("log_std") else "-",
            f"{np.mean(s['at']):.0%}" if s.get("at") else "-",
            f"{np.max(s['mu']):.3g}" if s.get("mu") else "-",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fidelity(root: str) -> list[str]:
    """The fidelity rerun: the paper's and the authors' SSPG beside our default, from the logs."""
    plot_curves(root)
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
        "![fidelity curves](../../benchmarks/results/fidelity/curves.png)\n",
    ]


def _against_default(groups) -> str:
    """Where each closed-form reading ends against the default, task by task, from the final eval means."""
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


def build() -> Study | None:
    root = os.path.join(RESULTS, "fidelity")
    if not os.path.isdir(root):
        return None
    parts = _fidelity(root)
    return Study("fidelity", parts[0].removeprefix("## ").strip(), table(root), "\n".join(parts[1:]))
