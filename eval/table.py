"""A sweep's results: curves with 95% bands, and tables of mean and IQM with stratified-bootstrap intervals.

    python eval/table.py SWEEP_DIR [SWEEP_DIR ...] [--steps 100000] [--reference ref.json] \
        [--baseline sac] [--out results]

Reads every run under the folders (`config.json` and `metrics/eval.csv`, as
`eval/plot.py`), grouped by env and agent. For each env and step budget (default:
the last evaluation step its runs reach), per agent: the number of seeds, the mean
and the interquartile mean (IQM) of the evaluation returns over seeds, each with a
95% stratified-bootstrap interval (`rliable`), and with `--baseline` each agent's
mean minus the baseline's, with a 95% bootstrap interval (seeds resampled within
each agent) and what it allows saying. A reference file (`--reference`, read by
`load_reference`) adds published figures as rows and as marks on the curves, and
the scores the aggregate over tasks divides by (default: the best agent's mean on
each task). Writes `<out>.md` and `<out>.png` (one panel per env, mean and 95% band).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import textwrap
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.plot import RunError, find_runs, has_rows, load_groups  # noqa: E402

REPS = 5000  # Bootstrap resamples.
KINDS = ("published", "measured")  # What a reference figure set is; its rows and marks say which.


@dataclasses.dataclass(frozen=True)
class Published:
    """A published figure set: `scores[env] = (mean, spread or None)` at `step`, from `source`."""

    agent: str
    source: str
    step: int | None  # None: the source does not state it (only training returns may lack it).
    scores: dict[str, tuple[float, float | None]]
    spread: str = "std"  # What the ± is, as the source reports it.
    kind: str = "published"  # Or "measured": a run someone made with this protocol, not a paper's or repository's.
    seeds: int | None = None  # The runs each figure is the mean of, where the source says; 1 is a run, not a mean.


@dataclasses.dataclass(frozen=True)
class Reference:
    """What results are held against: per-task scores to normalise by, and published figures."""

    normalise: dict[str, float]
    published: tuple[Published, ...]  # Evaluation returns, held against eval.csv.
    training: tuple[Published, ...] = ()  # Returns of the last training episode (train.csv), as some papers report.


def load_reference(path: str) -> Reference:
    """Reads a reference file: `{"normalise": {env: score}, "published": [{agent, source, step, scores}],
    "published_training": [...]}`, the last key's figures being returns of the last training episode
    (their `step` may be null where the source does not state it). A set may say `kind` (`KINDS`) and
    `seeds`, the runs each of its figures is the mean of (1: a single run, held against our seeds, not our mean).

    Each score is a mean or `[mean, spread]`; every key is optional. Raises RunError, in one line.
    """

    def number(value, where: str) -> float:
        # json reads NaN and Infinity as floats, and float() would take "700": a figure must be a finite number.
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise RunError(f"--reference {path}: {where} is {value!r}, not a finite number.")
        return float(value)

    def seeds(p) -> int | None:
        value = p.get("seeds")
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise RunError(f"--reference {path}: {p['agent']!r} has seeds {value!r}; it must be a whole number >= 1.")
        return value

    def kind(p) -> str:
        value = p.get("kind", "published")
        if value not in KINDS:
            raise RunError(f"--reference {path}: {p['agent']!r} has kind {value!r}; it must be one of {KINDS}.")
        return value

    try:
        with open(path) as f:
            raw = json.load(f)

        def figures(p, step_optional: bool = False) -> Published:
            step = p.get("step") if step_optional else p["step"]
            return Published(
                agent=str(p["agent"]),
                source=str(p["source"]),
                step=None if step is None else int(number(step, f"the step of {p['agent']!r}")),
                scores={
                    env: (number(v[0], f"{p['agent']!r} on {env}"), number(v[1], f"{p['agent']!r}'s spread on {env}"))
                    if isinstance(v, list)
                    else (number(v, f"{p['agent']!r} on {env}"), None)
                    for env, v in p["scores"].items()
                },
                spread=str(p.get("spread", "std")),
                kind=kind(p),
                seeds=seeds(p),
            )

        published = tuple(figures(p) for p in raw.get("published", []))
        training = tuple(figures(p, step_optional=True) for p in raw.get("published_training", []))
        normalise = {env: number(v, f"the normalising score of {env}") for env, v in raw.get("normalise", {}).items()}
    except OSError as error:
        raise RunError(f"--reference {path}: {error.strerror}.") from None
    except RunError:
        raise
    except (ValueError, KeyError, TypeError, AttributeError, IndexError) as error:
        raise RunError(
            f"--reference {path} is not a reference file ({type(error).__name__}: {error}); expected "
            '{"normalise": {env: score}, "published": [{"agent", "source", "step", "scores": {env: mean}}]}.'
        ) from None
    if any(v <= 0 for v in normalise.values()):
        raise RunError(f"--reference {path}: every normalising score must be positive.")
    return Reference(normalise, published, training)


def _estimates(scores: dict[str, np.ndarray], reps: int = REPS, seed: int = 0):
    """Mean and IQM with 95% stratified-bootstrap intervals, for `{agent: [seeds, tasks]}`.

    Each agent's draws start from `seed` on their own, so its interval depends on its scores only,
    not on which other agents share the table (a row stays put as other cells land).
    """
    from rliable import library as rly
    from rliable import metrics

    aggregate = lambda x: np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])
    points, intervals = {}, {}
    for agent, values in scores.items():
        np.random.seed(seed)  # rliable draws from numpy's global generator: fixed for a reproducible page.
        point, interval = rly.get_interval_estimates({agent: values}, aggregate, reps=reps)
        points[agent], intervals[agent] = point[agent], interval[agent]
    return points, intervals


def mean_difference(a: np.ndarray, b: np.ndarray, reps: int = REPS, seed: int = 0) -> tuple[float, float, float]:
    """`mean(a) - mean(b)` and its 95% percentile-bootstrap interval (seeds resampled within each agent)."""
    rng = np.random.default_rng(seed)
    draws = rng.choice(a, (reps, len(a))).mean(1) - rng.choice(b, (reps, len(b))).mean(1)
    low, high = np.percentile(draws, [2.5, 97.5])
    return float(a.mean() - b.mean()), float(low), float(high)


def aggregate_difference(
    pairs: list[tuple[np.ndarray, np.ndarray]], norm: float | list[float], reps: int = REPS, seed: int = 0
) -> tuple[float, float, float]:
    """The mean over tasks of `(mean(a) - mean(b)) / norm`, with a 95% interval resampling seeds within each task.

    `norm` is one score for every task, or one per pair (each task's normalising score in a reference).
    """
    norms = [float(norm)] * len(pairs) if np.isscalar(norm) else [float(n) for n in norm]
    if len(norms) != len(pairs):
        raise ValueError(f"aggregate_difference: {len(pairs)} tasks but {len(norms)} normalising scores.")
    rng = np.random.default_rng(seed)
    draws = np.zeros(reps)
    for (a, b), n in zip(pairs, norms):
        draws += (rng.choice(a, (reps, len(a))).mean(1) - rng.choice(b, (reps, len(b))).mean(1)) / n
    draws /= len(pairs)
    low, high = np.percentile(draws, [2.5, 97.5])
    point = float(np.mean([(a.mean() - b.mean()) / n for (a, b), n in zip(pairs, norms)]))
    return point, float(low), float(high)


MIN_SEEDS = 2  # Fewer seeds on either side give a zero-width interval: no verdict is drawn from them.


def verdict(low: float, high: float) -> str:
    """What a difference's interval allows saying."""
    return "ahead" if low > 0 else "behind" if high < 0 else "cannot tell apart"


VERDICTS = ("ahead", "behind", "cannot tell apart")  # `verdict`'s words, in the order readings list them.


def against(v: str, other: str) -> str:
    """A verdict with the other arm named: `ahead of sac`, `behind sac` or `indistinguishable from sac`."""
    return {"ahead": f"ahead of {other}", "behind": f"behind {other}"}.get(v, f"indistinguishable from {other}")


def _at(seeds: list[dict], step: int) -> np.ndarray:
    """The returns at `step` of the seeds whose evaluations reach it."""
    values = []
    for s in seeds:
        where = np.nonzero(s["steps"] == step)[0]
        if len(where):
            values.append(s["returns"][where[0]])
    return np.array(values)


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
    differences: dict[str, tuple[float, float, float]]  # agent -> (difference, low, high) from the baseline


def results(groups, budgets: list[int] | None, baseline: str | None) -> list[TaskResult]:
    """Every env at every budget."""
    out = []
    for env in sorted({env for env, _ in groups}):
        agents = sorted(a for e, a in groups if e == env)
        for step in _budgets(groups, env, budgets):
            scores = {a: v for a in agents if len(v := _at(groups[env, a], step))}
            runs = {a: len(groups[env, a]) for a in agents}
            out.append(TaskResult(env, step, scores, runs, _differences(scores, baseline)))
    return out


def _differences(scores: dict[str, np.ndarray], baseline: str | None) -> dict[str, tuple[float, float, float]]:
    """Each agent's mean difference from `baseline` with its interval, where both have `MIN_SEEDS` seeds."""
    if baseline not in scores or len(scores[baseline]) < MIN_SEEDS:
        return {}
    return {a: mean_difference(v, scores[baseline]) for a, v in scores.items() if a != baseline and len(v) >= MIN_SEEDS}


def precision_of(groups, env: str, agent: str) -> str:
    """The precision an agent's runs on `env` trained in (`config.json`), e.g. "float32", or several joined by "+"."""
    return "+".join(sorted({s.get("precision", "float32") for s in groups.get((env, agent), [])})) or "-"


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
        points, intervals = _estimates({a: v[:, None] for a, v in task.scores.items()})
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
            row = [agent, seeds, *([precision_of(groups, task.env, agent)] if mixed else [])]
            row += [_cell(mean, (low[0], high[0])), _cell(iqm, (low[1], high[1]))]
            if with_baseline:
                d = task.differences.get(agent)
                if d:
                    row.append(f"{d[0]:+.1f} [{d[1]:+.1f}, {d[2]:+.1f}]: {verdict(d[1], d[2])}")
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
    lines += _aggregate(groups, budgets, reference)
    return "\n".join(lines) + "\n"


def _aggregate(groups, budgets, reference: Reference) -> list[str]:
    """Scores divided by each task's reference (or best agent's mean), aggregated over tasks and seeds."""
    envs = sorted({env for env, _ in groups})
    if len(envs) < 2:
        return []
    agents = sorted({a for _, a in groups})
    complete = [a for a in agents if all((e, a) in groups for e in envs)]
    finals, steps = {}, {}
    for env in envs:
        step = steps[env] = _budgets(groups, env, budgets)[-1]
        finals[env] = {a: _at(groups[env, a], step) for a in complete}
        if any(len(v) == 0 for v in finals[env].values()):
            return [f"No aggregate yet: not every agent has step {step} on {env}.\n"]
    missing = [e for e in envs if e not in reference.normalise]
    if reference.normalise and missing:
        return [f"No aggregate: the reference has no normalising score for {missing[0]}.\n"]
    note = ""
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
            note = "Left out of the aggregate, where dividing by the best mean would magnify noise: " + "; ".join(
                f"{e} (best mean {norm[e]:.3g}, {why[e]})" for e in noisy
            )
            note += ". A reference file's normalising scores (--reference) would keep them."
            envs = [e for e in envs if e not in noisy]
            if len(envs) < 2:
                return [f"No aggregate: {note}\n"]
    lines = _aggregate_lines(envs, steps, finals, norm, used, complete, agents, reference)
    return lines + ([note] if note else []) + [""]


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
    points, intervals = _estimates(scores)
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


def verdicts_clause(by: dict[str, list[str]]) -> str:
    """`ahead on A, B and behind on C and indistinguishable from it on D`, from the tasks named per verdict."""
    parts = [f"{k} on {', '.join(by[k])}" for k in ("ahead", "behind") if by.get(k)]
    if by.get("cannot tell apart"):
        parts.append(f"indistinguishable from it on {', '.join(by['cannot tell apart'])}")
    return " and ".join(parts)


def reading(groups, budgets, baseline: str, reference: Reference | None = None) -> str:
    """The table in two sentences: which agent is ahead of the baseline where, as far as the intervals allow;
    and, with a reference, where the baseline itself stands against the published figures (a win over a
    baseline weaker than the published one says less).
    """
    tasks = results(groups, budgets, baseline)
    clauses, steps = [], set()
    for task_agent in sorted({a for _, a in groups} - {baseline}):
        by = {"ahead": [], "behind": [], "cannot tell apart": []}
        for task in tasks:
            if task_agent in task.differences:
                d, low, high = task.differences[task_agent]
                ours, theirs = precision_of(groups, task.env, task_agent), precision_of(groups, task.env, baseline)
                across = f", {ours} against {theirs}" if ours != theirs else ""  # Precision confounds it.
                by[verdict(low, high)].append(f"{task.env.split(':')[-1]} ({d:+.0f}{across})")
                steps.add(task.step)
        if not any(by.values()):
            continue
        clauses.append(f"{task_agent} is {verdicts_clause(by)}")
    sentences = []
    if clauses:
        when = f"At {steps.pop()} steps" if len(steps) == 1 else "At each task's last evaluation"
        sentences.append(f"{when}, by the 95% interval of its mean return minus {baseline}'s, {'; '.join(clauses)}.")
    sets = (reference or Reference({}, ())).published
    published = _against_published(tasks, baseline, sets) + _against_single_runs(tasks, baseline, sets)
    return " ".join(sentences + _steadiness(groups, tasks, baseline) + published)


LOOKBACK = 2  # Evaluations before the budget that an ahead or behind verdict is checked against.


def _steadiness(groups, tasks: list[TaskResult], baseline: str) -> list[str]:
    """One sentence: whether each ahead or behind verdict is also the verdict at the `LOOKBACK` evaluations
    before its budget (with 5 seeds a single evaluation can decide it: one seed's jump moves a mean far)."""
    unsteady, counts = [], set()
    for task in tasks:
        for agent, (_, low, high) in sorted(task.differences.items()):
            here = verdict(low, high)
            if here == "cannot tell apart":
                continue
            before = []
            for step in _steps_before(groups, task.env, (agent, baseline), task.step):
                scores = {a: _at(groups[task.env, a], step) for a in (agent, baseline)}
                if agent in (found := _differences(scores, baseline)):
                    d, lo, hi = found[agent]
                    before.append((step, verdict(lo, hi), d))
            if not before:
                continue
            counts.add(len(before))
            if any(v != here for _, v, _ in before):
                at = "; ".join(f"at {step} steps {v}, {d:+.0f}" for step, v, d in before)
                unsteady.append(f"{agent} {here} on {task.env.split(':')[-1]} at {task.step} steps ({at})")
    if not counts:
        return []
    n = f"{counts.pop()}" if len(counts) == 1 else f"up to {LOOKBACK}"
    evaluations = "evaluation" if n == "1" else "evaluations"
    if not unsteady:
        return [f"Each ahead or behind verdict is also the verdict at the {n} {evaluations} before its budget."]
    return [
        f"Checked against the {n} {evaluations} before its budget, a verdict that differs there is one "
        f"evaluation's, to be read with the curves: {'; '.join(unsteady)}."
    ]


def _steps_before(groups, env: str, agents: tuple[str, ...], step: int) -> list[int]:
    """The last `LOOKBACK` evaluation steps before `step` that some run of each of `agents` on `env` reached."""
    common = None
    for agent in agents:
        reached = {int(x) for s in groups.get((env, agent), []) for x in s["steps"] if x < step}
        common = reached if common is None else common & reached
    return sorted(common or ())[-LOOKBACK:]


def _held(tasks: list[TaskResult], baseline: str, published: Published):
    """`(task, our baseline's returns, their figure)` for each task that `published` has a figure for at its step."""
    for task in tasks:
        if task.step == published.step and task.env in published.scores and baseline in task.scores:
            yield task, task.scores[baseline], published.scores[task.env][0]


def _against_published(tasks: list[TaskResult], baseline: str, sets: tuple[Published, ...]) -> list[str]:
    """One sentence: the baseline's mean against every published figure, where our seeds' interval excludes it."""
    parts, level, total = [], 0, 0
    for published in sets:
        if published.seeds == 1:  # One draw: `_against_single_runs` places it among our seeds.
            continue
        by = {"below": [], "above": []}
        for task, ours, theirs in _held(tasks, baseline, published):
            _, low, high = mean_difference(ours, np.array([theirs]))  # The published mean is one fixed point.
            total += 1
            if low > 0 or high < 0:
                by["above" if low > 0 else "below"].append(
                    f"{task.env.split(':')[-1]} ({ours.mean():.0f} against {theirs:.0f})"
                )
            else:
                level += 1
        named = f"{published.agent} ({published.source})"
        for where, found in by.items():
            if found:
                parts.append(f"{where} {named} on {', '.join(found)}")
                named = "it"
    if not total:
        return []
    if not parts:
        return [f"Our {baseline}'s 95% interval over seeds includes every figure it is held against ({total})."]
    rest = f"; it includes the other {level} of {total} figures" if level else ""
    return [f"Our {baseline}, by the 95% interval of its mean over seeds, is {'; '.join(parts)}{rest}."]


def _against_single_runs(tasks: list[TaskResult], baseline: str, sets: tuple[Published, ...]) -> list[str]:
    """One sentence: each single-run figure placed among the baseline's seeds, with no verdict.

    A run is one draw of its algorithm's return, not a mean: held against our mean's interval it would be
    read as an exact mean. Among our n seeds, one run of the same distribution lies above (or below) all
    of them with chance 1 in n + 1, so with 5 seeds no single run can say "below" at 95%.
    """
    parts = []
    for published in sets:
        if published.seeds != 1:
            continue
        places = []
        for task, ours, theirs in _held(tasks, baseline, published):
            n, above = len(ours), int((ours > theirs).sum())
            name = task.env.split(":")[-1]
            if 0 < above < n or n < MIN_SEEDS:
                places.append(f"among them on {name} ({theirs:.0f}; {above} of {n} above it)")
            else:
                side = "above" if above == 0 else "below"
                places.append(
                    f"{side} all {n} on {name} ({theirs:.0f} against {ours.min():.0f} to {ours.max():.0f}; "
                    f"chance 1 in {n + 1} for one run of the same distribution)"
                )
        if places:
            parts.append(f"{published.agent} ({published.source}) lies {', '.join(places)}")
    if not parts:
        return []
    return [f"Held against our {baseline}'s seeds, not its mean, as a single run is one draw: {'; '.join(parts)}."]


def figure(groups, out: str, reference: Reference | None = None, budget: int | None = None) -> None:
    """Writes `draw`'s figure to `out`."""
    import matplotlib.pyplot as plt

    fig = draw(groups, reference, budget)
    fig.savefig(out, dpi=110, bbox_inches="tight")  # A legend wider than one panel is kept whole.
    plt.close(fig)


LEGEND_WIDTH = 70  # Characters a line of a published set's legend label holds: under a panel's width in small text.


def _steps(step: int) -> str:
    return f"{step // 1000}k" if step % 1000 == 0 else str(step)


def draw(groups, reference: Reference | None = None, budget: int | None = None):
    """One panel per env (mean and 95% band per agent, published figures as marks) and one legend for all.

    Each agent and each published set keeps its colour in every panel, so panels read against each other.
    Published figures past `budget` (the table's largest) are another table's and are left out: a mark at
    300k would squeeze a 100k table's curves into a third of each panel.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reference = reference or Reference({}, ())
    envs = sorted({env for env, _ in groups})
    agents = sorted({agent for _, agent in groups})
    palette = plt.get_cmap("tab10").colors
    colour = {agent: palette[i % len(palette)] for i, agent in enumerate(agents)}
    agent_labels = {}  # With the seeds each agent has: one count, or the fewest-most over its panels.
    for a in agents:
        n = sorted({len(has_rows(s)) for (_, b), s in groups.items() if b == a})
        agent_labels[a] = f"{a} (n={n[0]})" if len(n) == 1 else f"{a} (n={n[0]}-{n[-1]})"
    published = [p for p in reference.published if budget is None or p.step <= budget]
    named = [(p.agent, p.source) for p in published]  # Sets that differ only in their budget name it.
    rows = (len(envs) + 2) // 3  # At most 3 panels a row, the rows filled evenly (4 tasks: 2 x 2).
    cols = (len(envs) + rows - 1) // rows
    # A legend column is a panel wide (5 in, about 70 characters of small text with the mark): the sources'
    # long names wrap inside it rather than widening the figure past its panels.
    budgets = [f" at {_steps(p.step)}" if named.count((p.agent, p.source)) > 1 else "" for p in published]
    published_labels = [
        textwrap.fill(f"{p.agent}{at}, {p.kind} ({p.source})", width=LEGEND_WIDTH) for p, at in zip(published, budgets)
    ]
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.4 * rows + 0.8), squeeze=False)
    handles: dict[str, Any] = {}
    for ax, env in zip(axes.flat, envs):
        for (e, agent), seeds in sorted(groups.items()):
            seeds = has_rows(seeds)
            if e != env or not seeds:
                continue
            common = sorted(set.intersection(*(set(s["steps"].tolist()) for s in seeds)))
            values = np.stack([_at(seeds, t) for t in common], axis=1)  # [seeds, steps]
            # The mean's 95% bootstrap interval at each step (rows 0 and 1: low and high; column 0: the mean).
            band = np.array([_estimates({agent: values[:, [i]]}, reps=500)[1][agent][:, 0] for i in range(len(common))])
            (line,) = ax.plot(common, values.mean(0), color=colour[agent], label=agent)
            handles[agent_labels[agent]] = line
            ax.fill_between(common, band[:, 0], band[:, 1], color=colour[agent], alpha=0.25)
        for j, p in enumerate(published):
            if env in p.scores:
                mean, spread = p.scores[env]
                mark = palette[(len(agents) + j) % len(palette)]
                handles[published_labels[j]] = ax.errorbar(
                    [p.step], [mean], yerr=spread, fmt="xD^sv"[j % 5], color=mark, capsize=3, markersize=6
                )
        ax.set_title(env)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("evaluation return")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(envs) :]:
        ax.axis("off")
    # Agents first, then the published sets, each in its own order (not the order the panels first show them).
    labels = [k for k in [*agent_labels.values(), *published_labels] if k in handles]
    ncol = min(cols, len(labels))  # A column of the legend a panel wide: the published sets' labels are long.
    legend = fig.legend([handles[k] for k in labels], labels, loc="lower center", ncol=ncol, fontsize="small")
    fig.canvas.draw()  # The legend's height as drawn (wrapped labels take several lines) is what the panels leave.
    legend_height = legend.get_window_extent().height / fig.dpi
    fig.tight_layout(rect=(0, (legend_height + 0.1) / fig.get_size_inches()[1], 1, 1))
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="sweeps' --dir, or any folders of runs")
    parser.add_argument("--steps", type=int, nargs="*", help="step budgets (default: the last evaluation)")
    parser.add_argument("--reference", help="a JSON file of published figures and normalising scores")
    parser.add_argument("--baseline", help="an agent to compare the others against (e.g. sac)")
    parser.add_argument("--out", help="output stem (default: <first dir>/results)")
    args = parser.parse_args(argv)
    out = args.out or os.path.join(args.dirs[0], "results")
    try:
        groups = load_groups(find_runs(args.dirs))
        if not any(has_rows(seeds) for seeds in groups.values()):
            raise RunError(f"No evaluation rows under {', '.join(args.dirs)}.")
        reference = load_reference(args.reference) if args.reference else None
        if args.baseline and args.baseline not in {a for _, a in groups}:
            agents = ", ".join(sorted({a for _, a in groups}))
            raise RunError(f"--baseline {args.baseline} is not among the agents found ({agents}).")
    except (RunError, OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    text = tables(groups, args.steps, reference, args.baseline)
    if args.baseline:
        # At the largest budget only: verdicts of several budgets in one sentence would read as one.
        text += "\n" + reading(groups, args.steps and [max(args.steps)], args.baseline, reference) + "\n"
    command = " ".join(["python eval/table.py", *(argv if argv is not None else sys.argv[1:])])
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out + ".md", "w") as f:
        f.write(f"<!-- Generated by: {command} -->\n\n{text}")
    figure(groups, out + ".png", reference, max(args.steps) if args.steps else None)
    print(text, end="")
    print(f"Wrote {out}.md and {out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
