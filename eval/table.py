"""A sweep's results: curves with 95% bands, and tables of mean and IQM with stratified-bootstrap intervals.

    python eval/table.py sweeps-out/dmc100k [--steps 100000 500000] [--reference ref.json] [--out results]

Reads every run under the folder (`config.json` and `metrics/eval.csv`, as
`eval/plot.py`), grouped by env and agent. For each env and step budget (default:
the last evaluation step all runs share), per agent: the number of seeds, the mean
and the interquartile mean (IQM) of the final evaluation returns over seeds, each
with a 95% stratified-bootstrap interval (`rliable`). The aggregate row normalises
each task's scores by a reference (`--reference`, a JSON `{env: score}`) or, by
default, by the best agent's mean on that task, then aggregates over tasks and
seeds. Writes `<out>.md` and `<out>.png` (one panel per env, mean and 95% band).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.plot import RunError, find_runs, load_groups  # noqa: E402

REPS = 5000  # Bootstrap resamples.


def _estimates(scores: dict[str, np.ndarray], reps: int = REPS, seed: int = 0):
    """Mean and IQM with 95% stratified-bootstrap intervals, for `{agent: [seeds, tasks]}`."""
    from rliable import library as rly
    from rliable import metrics

    np.random.seed(seed)  # rliable draws from numpy's global generator: fixed for a reproducible page.
    aggregate = lambda x: np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])
    return rly.get_interval_estimates(scores, aggregate, reps=reps)


def _at(seeds: list[dict], step: int) -> np.ndarray | None:
    values = []
    for s in seeds:
        where = np.nonzero(s["steps"] == step)[0]
        if len(where) == 0:
            return None
        values.append(s["returns"][where[0]])
    return np.array(values)


def _num(x: float) -> str:
    return f"{x:.1f}" if abs(x) >= 10 else f"{x:.3g}"


def _cell(point: float, interval) -> str:
    return f"{_num(point)} [{_num(interval[0])}, {_num(interval[1])}]"


def tables(groups, budgets: list[int] | None, reference: dict[str, float] | None) -> str:
    envs = sorted({env for env, _ in groups})
    agents = sorted({agent for _, agent in groups})
    lines = []
    for env in envs:
        steps = budgets or [min(max(s["steps"]) for (e, _), seeds in groups.items() if e == env for s in seeds)]
        for step in steps:
            scores = {a: v[:, None] for a in agents if (v := _at(groups.get((env, a), []), step)) is not None}
            if not scores:
                continue
            points, intervals = _estimates(scores)
            lines += [
                f"### {env} at {step} steps\n",
                "| agent | seeds | mean [95% CI] | IQM [95% CI] |",
                "|---|---|---|---|",
            ]
            for agent in scores:
                mean, iqm = points[agent]
                low, high = intervals[agent]
                row = [agent, str(len(scores[agent])), _cell(mean, (low[0], high[0])), _cell(iqm, (low[1], high[1]))]
                lines.append("| " + " | ".join(row) + " |")
            lines.append("")
    lines += _aggregate(groups, envs, agents, budgets, reference)
    return "\n".join(lines) + "\n"


def _aggregate(groups, envs, agents, budgets, reference) -> list[str]:
    if len(envs) < 2:
        return []
    per_agent: dict[str, list[np.ndarray]] = {a: [] for a in agents}
    for env in envs:
        step = (budgets or [None])[-1] or min(
            max(s["steps"]) for (e, _), seeds in groups.items() if e == env for s in seeds
        )
        finals = {a: _at(groups.get((env, a), []), step) for a in agents}
        if any(v is None for v in finals.values()):
            return [f"No aggregate: not every agent has step {step} on {env}.\n"]
        norm = reference[env] if reference else max(v.mean() for v in finals.values())
        for a in agents:
            per_agent[a].append(finals[a] / (norm if norm else 1.0))
    seeds = min(len(v) for vs in per_agent.values() for v in vs)
    scores = {a: np.stack([v[:seeds] for v in vs], axis=1) for a, vs in per_agent.items()}
    points, intervals = _estimates(scores)
    by = "the reference scores given" if reference else "the best agent's mean on each task"
    lines = [
        f"### Aggregate over {len(envs)} tasks (scores divided by {by}; {seeds} seeds per task)\n",
        "| agent | tasks x seeds | mean [95% CI] | IQM [95% CI] |",
        "|---|---|---|---|",
    ]
    for a in agents:
        (mean, iqm), (low, high) = points[a], intervals[a]
        lines.append(
            f"| {a} | {len(envs)} x {seeds} | {mean:.3f} [{low[0]:.3f}, {high[0]:.3f}] | "
            f"{iqm:.3f} [{low[1]:.3f}, {high[1]:.3f}] |"
        )
    return lines + [""]


def figure(groups, out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({env for env, _ in groups})
    cols = min(3, len(envs))
    rows = (len(envs) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.6 * rows), squeeze=False)
    for ax, env in zip(axes.flat, envs):
        for (e, agent), seeds in sorted(groups.items()):
            if e != env:
                continue
            common = sorted(set.intersection(*(set(s["steps"].tolist()) for s in seeds)))
            values = np.stack([_at(seeds, t) for t in common], axis=1)  # [seeds, steps]
            # The mean's 95% bootstrap interval at each step (rows 0 and 1: low and high; column 0: the mean).
            band = np.array([_estimates({agent: values[:, [i]]}, reps=500)[1][agent][:, 0] for i in range(len(common))])
            ax.plot(common, values.mean(0), label=f"{agent} (n={len(seeds)})")
            ax.fill_between(common, band[:, 0], band[:, 1], alpha=0.25)
        ax.set_title(env)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("evaluation return")
        ax.grid(alpha=0.3)
        ax.legend()
    for ax in list(axes.flat)[len(envs) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir", help="a sweep's --dir, or any folder of runs")
    parser.add_argument("--steps", type=int, nargs="*", help="step budgets (default: the last shared evaluation)")
    parser.add_argument("--reference", help="JSON file {env: score} to normalise the aggregate by")
    parser.add_argument("--out", help="output stem (default: <dir>/results)")
    args = parser.parse_args(argv)
    out = args.out or os.path.join(args.dir, "results")
    try:
        groups = load_groups(find_runs([args.dir]))
        if not groups:
            raise RunError(f"No evaluation rows under {args.dir}.")
        reference = None
        if args.reference:
            with open(args.reference) as f:
                reference = {k: float(v) for k, v in json.load(f).items()}
            missing = sorted({env for env, _ in groups} - set(reference))
            if missing:
                raise RunError(f"--reference {args.reference} has no score for {missing[0]}.")
    except (RunError, OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    text = tables(groups, args.steps, reference)
    command = " ".join(["python eval/table.py", *(argv if argv is not None else sys.argv[1:])])
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out + ".md", "w") as f:
        f.write(f"<!-- Generated by: {command} -->\n\n{text}")
    figure(groups, out + ".png")
    print(text, end="")
    print(f"Wrote {out}.md and {out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
