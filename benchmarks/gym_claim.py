"""The Gymnasium table's reading (RESULTS.md): does the paper's claim hold, and our training returns beside its Table 1.

The paper claims SSPG "performs comparably or outperforms SAC in all environments". Here that is
a verdict per task from the 95% bootstrap interval of an SSPG arm's mean evaluation return minus
SAC's (`eval.table.results`): the claim holds for an arm when it is behind on no task, and is
not decided while a task has no verdict yet. Where an arm is behind, `behind_reasons` says what
its learner logs against SAC's on that task (no per-task tuning follows from it). The paper's own
metric, the return of the last training episode, is set beside its Table 1 (Gym v2) with that caveat,
and read by the same intervals (`training_reading`): training episodes act on the policy's samples,
evaluation on `tanh(mu)`, so the two metrics can disagree, and the page says where. Our default (alpha
learned) is also held against the paper's setting (alpha fixed at 0.2) task by task
(`default_against_paper`). Over all tasks, `aggregate_claim` gives each arm's mean over tasks of its
difference from SAC, each task's divided by its normalising score, with the same kind of interval.
"""

from __future__ import annotations

import math
import os

import numpy as np

from benchmarks.learner_stats import LearnerStats
from eval.table import (
    MIN_SEEDS,
    Published,
    against,
    aggregate_difference,
    mean_difference,
    results,
    verdict,
    verdicts_clause,
)

SSPG_ARMS = ("sspg", "sspg-fixed")


def claim(groups, step: int, tasks: int, baseline: str = "sac", arms=SSPG_ARMS) -> str:
    """One sentence per arm: whether it is behind `baseline` on none of the `tasks` tasks at `step`."""
    found = results(groups, [step], baseline)
    sentences = []
    for arm in arms:
        verdicts = {t.env.split(":")[-1]: verdict(*t.differences[arm][1:]) for t in found if arm in t.differences}
        if verdicts:
            sentences.append(_claim(arm, verdicts, tasks, baseline))
    return " ".join(sentences)


def aggregate_claim(
    groups, step: int, normalise: dict[str, float], tasks: int, baseline: str = "sac", arms=SSPG_ARMS
) -> str:
    """Each arm's verdict over all `tasks` tasks: the mean over tasks of its mean return minus `baseline`'s,
    each task's divided by `normalise[env]`, with a 95% interval resampling seeds within each task
    (`eval.table.aggregate_difference`); an arm short of a task, or of `MIN_SEEDS` seeds on one, has none."""
    found = [t for t in results(groups, [step], baseline) if t.env in normalise]
    said = []
    for arm in arms:
        tasks_with = [t for t in found if arm in t.differences]  # Both sides have MIN_SEEDS seeds at `step`.
        if len(tasks_with) < tasks:
            continue
        pairs = [(t.scores[arm], t.scores[baseline]) for t in tasks_with]
        point, low, high = aggregate_difference(pairs, [normalise[t.env] for t in tasks_with])
        said.append(f"{arm} is {against(verdict(low, high), baseline)} ({point:+.3f} [{low:+.3f}, {high:+.3f}])")
    if not said:
        return ""
    return (
        f"Over all {tasks} tasks (each task's mean return minus {baseline}'s, divided by its normalising score as "
        f"in the aggregate, averaged over tasks, with its 95% interval): " + "; ".join(said) + "."
    )


def _claim(arm: str, verdicts: dict[str, str], tasks: int, baseline: str) -> str:
    """Whether `arm`, with a verdict per task so far, is behind `baseline` on none of `tasks` tasks."""
    behind = [env for env, v in verdicts.items() if v == "behind"]
    if behind:
        return f"For {arm} the paper's claim does not hold here: it is behind {baseline} on {', '.join(behind)}."
    if len(verdicts) < tasks:
        return (
            f"For {arm} the claim is not decided yet: {len(verdicts)} of the {tasks} tasks have a verdict so far, "
            f"and it is behind {baseline} on none of them ({', '.join(verdicts)})."
        )
    return (
        f"For {arm} the paper's claim holds here: it is ahead of or indistinguishable from {baseline} on "
        f"all {tasks} tasks."
    )


def training_reading(
    returns: dict[str, dict[str, np.ndarray]],
    groups,
    stats: dict[tuple[str, str], LearnerStats],
    step: int,
    tasks: int,
    baseline: str = "sac",
    arms=SSPG_ARMS,
) -> str:
    """The paper's metric read as the evaluations are: a verdict per task, where it differs, and the claim.

    `returns` is `last_training_returns`'. Training episodes act on the policy's samples and evaluation on
    `tanh(mu)`, so where the two verdicts differ the sentence gives both policies' entropy beside the
    uniform policy's: a temperature that keeps the samples wide costs training returns, not evaluation's.
    """
    evaluation = {t.env: t.differences for t in results(groups, [step], baseline)}
    sentences = []
    for arm in arms:
        found = {}  # {env: (verdict, difference, our mean, baseline's mean)}
        for env in sorted(returns):
            ours, theirs = returns[env].get(arm), returns[env].get(baseline)
            if ours is None or theirs is None or min(len(ours), len(theirs)) < MIN_SEEDS:
                continue
            difference, low, high = mean_difference(ours, theirs)
            found[env] = (verdict(low, high), difference, ours.mean(), theirs.mean())
        if not found:
            continue
        by = {"ahead": [], "behind": [], "cannot tell apart": []}
        for env, (v, difference, ours, theirs) in found.items():
            name = env.split(":")[-1]
            by[v].append(
                f"{name} ({difference:+.0f})"
                if v != "behind"
                else f"{name} ({difference:+.0f}: {ours:.0f} against {theirs:.0f})"
            )
        sentences.append(
            f"Read as the evaluations are (the 95% interval of its mean over seeds minus {baseline}'s), {arm} is "
            f"{verdicts_clause(by)}."
        )
        for env, (v, *_) in found.items():
            other = evaluation.get(env, {}).get(arm)
            if other is None or verdict(*other[1:]) == v:
                continue
            name, ours, theirs = env.split(":")[-1], stats.get((env, arm)), stats.get((env, baseline))
            why = ""
            if ours is not None and theirs is not None:
                why = (
                    f": its policy's entropy is {ours.entropy:.2f} against {baseline}'s {theirs.entropy:.2f} "
                    f"(uniform {ours.action_dims * math.log(2):.2f}), and training episodes act on its samples, "
                    "evaluation on `tanh(mu)`"
                )
            sentences.append(
                f"On {name} it differs from the evaluation's verdict ({verdict(*other[1:])}, {other[0]:+.0f}){why}."
            )
        said = _claim(arm, {e.split(":")[-1]: f[0] for e, f in found.items()}, tasks, baseline)
        sentences.append("On the paper's metric, " + said[0].lower() + said[1:])
    return " ".join(sentences)


def default_against_paper(
    groups, stats: dict[tuple[str, str], LearnerStats], step: int, default: str = "sspg", paper: str = "sspg-fixed"
) -> str:
    """Our default (learned alpha) against the paper's setting (alpha fixed at 0.2), by the same intervals.

    The evaluation's verdict per task of `default`'s mean minus `paper`'s; where they differ, both arms'
    alpha and entropy at the last training episode: a learned alpha tuned toward -|A| acts as SAC's
    does, where the paper's fixed 0.2 keeps the policy wider.
    """
    by: dict[str, list[str]] = {"ahead": [], "behind": [], "cannot tell apart": []}
    apart = []
    for task in results(groups, [step], paper):
        if default not in task.differences:
            continue
        difference, low, high = task.differences[default]
        name, v = task.env.split(":")[-1], verdict(low, high)
        by[v].append(f"{name} ({difference:+.0f})")
        ours, theirs = stats.get((task.env, default)), stats.get((task.env, paper))
        if v != "cannot tell apart" and ours is not None and theirs is not None:
            apart.append(
                f"on {name} its alpha ends at {ours.alpha:.3g} with entropy {_entropy(ours)}, against {paper}'s "
                f"{theirs.alpha:.3g} with {_entropy(theirs)}"
            )
    if not any(by.values()):
        return ""
    said = (
        f"Our default against the paper's setting, by the same intervals ({default}'s mean evaluation return minus "
        f"{paper}'s at {step} steps): {default} is {verdicts_clause(by)}."
    )
    if apart:
        said += " Where they differ, " + "; ".join(apart) + "."
    return said


def _entropy(st: LearnerStats) -> str:
    return f"{st.entropy:.2f}" + ("" if st.target is None else f" (target {st.target:g})")


def behind_reasons(
    groups, stats: dict[tuple[str, str], LearnerStats], step: int, baseline: str = "sac", arms=SSPG_ARMS
) -> str:
    """A sentence per task and arm behind `baseline` at `step`: its learner's logs against the baseline's.

    The sentence leads with the first of these that sets the arm apart (thresholds: a factor of 2 and
    half a nat, half the log-std entries), then gives all four: a temperature that holds it nearer
    random (alpha above twice the baseline's and entropy half a nat above), a log-std at its upper
    bound, a Q on another scale (a factor of 2 either way), or none of them.
    """
    sentences = []
    for task in results(groups, [step], baseline):
        name = task.env.split(":")[-1]
        for arm in arms:
            if arm not in task.differences or verdict(*task.differences[arm][1:]) != "behind":
                continue
            behind = f"On {name}, {arm} is behind {baseline} by {-task.differences[arm][0]:.0f}"
            ours, theirs = stats.get((task.env, arm)), stats.get((task.env, baseline))
            if ours is None or theirs is None:
                sentences.append(f"{behind}; its learner logs do not reach {step} steps.")
                continue
            sentences.append(f"{behind}: {_why(ours, theirs, baseline)}; {_against(ours, theirs, baseline)}.")
    return " ".join(sentences)


def _why(ours: LearnerStats, theirs: LearnerStats, baseline: str = "sac") -> str:
    if ours.alpha > 2 * theirs.alpha and ours.entropy > theirs.entropy + 0.5:
        return f"its temperature holds it nearer random than {baseline}'s"
    if ours.log_std_at_max > 0.5:
        return "its log-std sits at its upper bound"
    if ours.q > 0 < theirs.q and not 0.5 <= ours.q / theirs.q <= 2:
        return f"its Q is on another scale ({ours.q / theirs.q:.2g}x {baseline}'s)"
    return f"none of alpha, entropy, log-std or Q sets it apart from {baseline}"


def _against(ours: LearnerStats, theirs: LearnerStats, baseline: str) -> str:
    """Alpha (learned or fixed), entropy (against its target), log-std at bound and Q: the arm's, then baseline's."""

    def alpha(st: LearnerStats) -> str:
        return f"{st.alpha:.3g}" + (" fixed" if st.target is None else " learned")

    return (
        f"alpha {alpha(ours)} against {baseline}'s {alpha(theirs)}, entropy {_entropy(ours)} against "
        f"{_entropy(theirs)}, log-std at bound {ours.log_std_at_max:.2f} against {theirs.log_std_at_max:.2f}, "
        f"Q {ours.q:.0f} against {theirs.q:.0f}"
    )


def last_training_returns(runs: list[str], step: int, label) -> dict[str, dict[str, np.ndarray]]:
    """`{env: {arm: [seeds]}}`: each seed's return of its last training episode ending by `step`.

    A seed counts when that episode ends within 1000 steps of `step` (an episode is at most 1000),
    so a seed short of the budget is left out. `label(config)` names a run's arm.
    """
    from launch.loggers import read_rows
    from launch.training.resolve import read_config_json

    out: dict[str, dict[str, list[float]]] = {}
    for run in runs:
        config = read_config_json(run)
        _, rows = read_rows(os.path.join(run, "metrics", "train.csv"))
        rows = [r for r in rows if int(float(r["step"])) <= step and r.get("episode_return") not in (None, "")]
        if config and rows and int(float(rows[-1]["step"])) >= step - 1000:
            out.setdefault(config["env"], {}).setdefault(label(config), []).append(float(rows[-1]["episode_return"]))
    return {env: {arm: np.asarray(v) for arm, v in arms.items()} for env, arms in out.items()}


def training_table(scores: dict[str, dict[str, np.ndarray]], paper: Published | None, arms: list[str]) -> str:
    """Our last training episodes (mean ± std over seeds, and how many) beside the paper's Table 1."""
    head = ["task", *([f"{paper.agent}"] if paper else []), *arms]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for env in sorted(scores):
        row = [env]
        if paper:
            mean, spread = paper.scores.get(env, (None, None))
            row.append("-" if mean is None else f"{mean:.0f}" + (f" ± {spread:.0f}" if spread is not None else ""))
        for arm in arms:
            v = scores[env].get(arm)
            row.append("-" if v is None else f"{v.mean():.0f} ± {v.std():.0f} ({len(v)})")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"
