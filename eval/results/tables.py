"""A sweep's tables: per task and budget, each agent's mean and IQM with 95% intervals, its difference from a
baseline with the margin rule's verdict, the reference's figures as rows; the aggregate over tasks.

Reads what `eval.plot.load_groups` gives (`{(env, agent): [seed]}`); the statistics are `eval.results.stats`',
the verdicts `eval.results.verdicts`'.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from eval.plot import has_rows
from eval.results.comparisons import compare, floor, precision_of
from eval.results.reference import Reference
from eval.results.stats import MIN_SEEDS, at, estimates
from eval.results.verdicts import Verdict


def _num(x: float) -> str:
    return f"{x:.1f}" if abs(x) >= 10 else f"{x:.3g}"


def _cell(point: float, interval) -> str:
    return f"{_num(point)} [{_num(interval[0])}, {_num(interval[1])}]"


def _budgets(groups, env: str, budgets: list[int] | None) -> list[int]:
    reached = [int(max(s["steps"])) for (e, _), seeds in groups.items() if e == env for s in has_rows(seeds)]
    return sorted(budgets) if budgets else ([max(reached)] if reached else [])


@dataclasses.dataclass
class TaskResult:
    """One env at one step: each agent's final returns, and differences from the baseline."""

    env: str
    step: int
    scores: dict[str, np.ndarray]  # agent -> [seeds]
    runs: dict[str, int]  # agent -> how many runs it has on this env (seeds short of `step` included)
    differences: dict[str, Verdict]  # agent -> its difference from the baseline, interval, margin


def results(groups, budgets: list[int] | None, baseline: str | None) -> list[TaskResult]:
    """Every env at every budget."""
    out = []
    for env in sorted({env for env, _ in groups}):
        agents = sorted(a for e, a in groups if e == env)
        for step in _budgets(groups, env, budgets):
            scores = {a: v for a in agents if len(v := at(groups[env, a], step))}
            runs = {a: len(groups[env, a]) for a in agents}
            out.append(TaskResult(env, step, scores, runs, _differences(scores, baseline, floor(groups, env))))
    return out


def _differences(scores: dict[str, np.ndarray], baseline: str | None, low: float | None) -> dict[str, Verdict]:
    """Each agent's difference from `baseline` (interval, margin from the random policy's return `low`), where
    both have `MIN_SEEDS` seeds."""
    if baseline not in scores:
        return {}
    found = {a: compare(v, scores[baseline], low) for a, v in scores.items() if a != baseline}
    return {a: v for a, v in found.items() if v is not None}


def mixed_precisions(groups) -> bool:
    """Whether the runs of `groups` trained in more than one precision (a table then says which each row ran in)."""
    return len({s.get("precision", "float32") for seeds in groups.values() for s in seeds}) > 1


def tables(groups, budgets, reference: Reference | None = None, baseline: str | None = None) -> str:
    reference = reference or Reference({}, ())
    lines = []
    tasks = results(groups, budgets, baseline)
    mixed = mixed_precisions(groups)
    for task in tasks:
        if not task.scores:
            continue
        points, intervals = estimates({a: v[:, None] for a, v in task.scores.items()})
        with_baseline = baseline is not None and baseline in task.scores
        header = (
            "| agent | seeds |"
            + (" precision |" if mixed else "")
            + " mean [95% CI] | IQM [95% CI] |"
            + (f" mean - {baseline} [95% CI] |" if with_baseline else "")
        )
        lines += [f"### {task.env} at {task.step} steps\n", header, "|---" * header.count(" |") + "|"]
        for agent, values in task.scores.items():
            (mean, iqm), (low, high) = points[agent], intervals[agent]
            seeds = str(len(values)) + (f" of {task.runs[agent]}" if len(values) < task.runs[agent] else "")
            if len(values) == 2:  # A bootstrap of two values spans them: say so rather than call it a 95% interval.
                seeds += " (the interval spans its 2 seeds' values)"
            row = [agent, seeds, *([precision_of(groups, task.env, agent)] if mixed else [])]
            row += [_cell(mean, (low[0], high[0])), _cell(iqm, (low[1], high[1]))]
            if with_baseline:
                d = task.differences.get(agent)
                if d:
                    row.append(f"{d.shown(1)}: {d.word} (margin {d.margin:.1f})")
                else:
                    row.append("-" if agent == baseline else f"no verdict: fewer than {MIN_SEEDS} seeds")
            lines.append("| " + " | ".join(row) + " |")
        for p in reference.published:
            if p.step == task.step and task.env in p.scores:
                mean, spread = p.scores[task.env]
                shown = _num(mean) + (f" ± {_num(spread)} ({p.spread})" if spread is not None else "")
                lines.append(
                    f"| {p.agent}, {p.kind} ({p.source}) | - |{' - |' if mixed else ''} {shown} | - |"
                    + (" - |" if with_baseline else "")
                )
        short = [a for a, v in task.scores.items() if len(v) < task.runs[a]]
        missing = [a for a in task.runs if a not in task.scores]
        if short or missing:
            lines.append(
                f"\nIn progress at {task.step} steps: "
                + ", ".join([*(f"{a} ({task.runs[a] - len(task.scores[a])} seeds short)" for a in short), *missing])
                + "."
            )
        lines.append("")
    shown = {t.step for t in tasks}
    elsewhere = sorted({(p.agent, p.step) for p in reference.published if p.step not in shown}, key=str)
    if elsewhere:  # A reference at another budget: said, not dropped silently.
        lines.append(
            "Reference figures at budgets these tables do not show (pass `--steps` to see them): "
            + ", ".join(f"{agent} at {step}" for agent, step in elsewhere)
            + ".\n"
        )
    lines += _aggregate(groups, budgets, reference)
    return "\n".join(lines) + "\n"


def _aggregate(groups, budgets, reference: Reference) -> list[str]:
    """Scores divided by each task's reference (or best agent's mean), aggregated over tasks and seeds."""
    envs = sorted({env for env, _ in groups})
    if len(envs) < 2:
        return []
    unscored = [e for e in envs if reference.normalise and e not in reference.normalise]
    if unscored:  # Left out and said, rather than dropping the aggregate over the tasks the reference does score.
        envs = [e for e in envs if e not in unscored]
        left = f"the reference has no normalising score for {', '.join(unscored)}"
        if len(envs) < 2:
            return [f"No aggregate: {left}.\n"]
    agents = sorted({a for e, a in groups if e in envs})
    envs, complete = _coverage(groups, envs, agents)
    if not complete:
        return ["No aggregate yet: no agent has run two of the tasks.\n"]
    behind = sorted({e for e, _ in groups} - set(envs) - set(unscored))
    finals, steps = {}, {}
    for env in envs:
        step = steps[env] = _budgets(groups, env, budgets)[-1]
        finals[env] = {a: at(groups[env, a], step) for a in complete}
        if any(len(v) == 0 for v in finals[env].values()):
            return [f"No aggregate yet: not every agent has step {step} on {env}.\n"]
    said = [left] if unscored else []
    if behind:
        said.append(f"{', '.join(behind)} (some agents have not run {'it' if len(behind) == 1 else 'them'} yet)")
    note = f"Left out of the aggregate: {'; '.join(said)}." if said else ""
    if reference.normalise:
        norm = {e: reference.normalise[e] for e in envs}
        used = {e: f"{norm[e]:g} (reference)" for e in envs}
    else:
        best = {e: max(finals[e], key=lambda a, e=e: finals[e][a].mean()) for e in envs}
        norm = {e: float(finals[e][best[e]].mean()) for e in envs}
        used = {e: f"{norm[e]:.4g} ({best[e]}'s mean)" for e in envs}
        largest = max(norm.values())
        why = {e: _near_zero(finals[e][best[e]], norm[e], largest) for e in envs}
        noisy = [e for e in envs if why[e]]
        if noisy:
            note += (
                " " * bool(note) + "Left out of the aggregate, where dividing by the best mean would magnify noise: "
            )
            note += "; ".join(f"{e} (best mean {norm[e]:.3g}, {why[e]})" for e in noisy)
            note += ". A reference file's normalising scores (--reference) would keep them."
            envs = [e for e in envs if e not in noisy]
            if len(envs) < 2:
                return [f"No aggregate: fewer than 2 tasks are left. {note}\n"]
    lines = _aggregate_lines(envs, steps, finals, norm, used, complete, agents, reference)
    return lines + ([note] if note else []) + [""]


def _coverage(groups, envs: list[str], agents: list[str]) -> tuple[list[str], list[str]]:
    """The tasks and agents the aggregate holds: of every set of agents, the one whose tasks in common (at least 2)
    cover the most task x agent cells, ties to more tasks. An arm run on one task only (a control) stays out
    rather than shrinking the tasks to its one; a task whose other agents have not run yet (a study in progress)
    stays out rather than shrinking the agents to those that have."""
    if len(agents) > 12:  # 4096 subsets; past that, the agents run on every task.
        return envs, [a for a in agents if all((e, a) in groups for e in envs)]
    best: tuple[int, int, list[str], list[str]] = (0, 0, envs, [])
    for size in range(len(agents), 0, -1):
        for chosen in itertools.combinations(agents, size):
            tasks = [e for e in envs if all((e, a) in groups for a in chosen)]
            if len(tasks) >= 2 and (len(tasks) * size, len(tasks)) > best[:2]:
                best = (len(tasks) * size, len(tasks), tasks, list(chosen))
    return best[2], best[3]


NEAR_ZERO_FRACTION = 0.01  # A best mean under this fraction of the largest task's is a normaliser near zero.


def _near_zero(values: np.ndarray, mean: float, largest: float) -> str:
    """Why a task's best mean is too close to zero to divide by, or "" where it is not: within two
    standard errors of zero (its seeds'), or under `NEAR_ZERO_FRACTION` of the largest task's best
    mean (returns of another scale)."""
    sem = float(values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else 0.0
    if mean <= 0 or mean <= 2 * sem:
        return f"within 2 standard errors ({2 * sem:.3g}) of 0"
    if mean < NEAR_ZERO_FRACTION * largest:
        return f"under {NEAR_ZERO_FRACTION:.0%} of the largest task's {largest:.3g}"
    return ""


def _aggregate_lines(envs, steps, finals, norm, used, complete, agents, reference: Reference) -> list[str]:
    """The aggregate's table over `envs` at `steps[env]`, each task's returns divided by `norm[env]` (`used`
    says how); a published set joins it where it has every task at the aggregate's budget."""
    seeds = min(len(finals[e][a]) for e in envs for a in complete)
    scores = {a: np.stack([finals[e][a][:seeds] / norm[e] for e in envs], axis=1) for a in complete}
    points, intervals = estimates(scores)
    divisors = {norm[e] for e in envs}
    if not reference.normalise:
        by = "the best agent's mean on each task"
    elif len(divisors) == 1:
        by = f"{divisors.pop():g}, the reference's normalising score for every task"
    else:
        by = "each task's normalising score in the reference"
    lines = [
        f"### Aggregate over {len(envs)} tasks (returns divided by {by}; {seeds} seeds per task)\n",
        "| agent | tasks x seeds | mean [95% CI] | IQM [95% CI] |",
        "|---|---|---|---|",
    ]
    for a in complete:
        (mean, iqm), (low, high) = points[a], intervals[a]
        lines.append(
            f"| {a} | {len(envs)} x {seeds} | {mean:.3f} [{low[0]:.3f}, {high[0]:.3f}] | "
            f"{iqm:.3f} [{low[1]:.3f}, {high[1]:.3f}] |"
        )
    for p in reference.published:
        if all(e in p.scores and p.step == steps[e] for e in envs):  # Another budget's figures are not these.
            mean = np.mean([p.scores[e][0] / norm[e] for e in envs])
            lines.append(f"| {p.agent}, {p.kind} ({p.source}) | {len(envs)} x - | {mean:.3f} | - |")
    left = [a for a in agents if a not in complete]
    if left:
        lines.append(f"\nNot in the aggregate (not run on every task): {', '.join(left)}.")
    lines.append("\nNormalised by: " + ", ".join(f"{e} {used[e]}" for e in envs) + ".")
    return lines
