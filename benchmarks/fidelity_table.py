"""The fidelity rerun's table: each task and variant, our evaluation beside the paper's metric and the log-std.

    python benchmarks/fidelity_table.py benchmarks/results/fidelity

Per variant (3 seeds): the deterministic evaluation return at the last step (mean ±
std over seeds) and its best mean over evaluations; the paper's metric, the return
of the last training episode (Table 1 of the paper); the policy's log-std at the
end (mean over the batch and dimensions, and the fraction of dimensions at the
upper bound 2), and the largest |mu| any update logged.
"""

from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.plot import agent_label, aggregate, find_runs, load_groups  # noqa: E402
from launch.loggers import read_rows  # noqa: E402
from launch.training.resolve import read_config_json  # noqa: E402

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
            f"{last.mean():.1f} ± {last.std():.1f}",
            f"{np.mean(s['log_std']):.2f}" if s.get("log_std") else "-",
            f"{np.mean(s['at']):.0%}" if s.get("at") else "-",
            f"{np.max(s['mu']):.3g}" if s.get("mu") else "-",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(table(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/fidelity"), end="")
