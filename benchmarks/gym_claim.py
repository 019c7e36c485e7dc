"""The Gymnasium table's reading (RESULTS.md): does the paper's claim hold, and our training returns beside its Table 1.

The paper claims SSPG "performs comparably or outperforms SAC in all environments". Here that is
a verdict per task from the 95% bootstrap interval of an SSPG arm's mean evaluation return minus
SAC's (`eval.table.results`): the claim holds for an arm when it is behind on no task, and is
not decided while a task has no verdict yet. The paper's own metric, the return of the last
training episode, is set beside its Table 1 (Gym v2) with that caveat.
"""

from __future__ import annotations

import os

import numpy as np

from eval.table import Published, results, verdict

SSPG_ARMS = ("sspg", "sspg-fixed")


def claim(groups, step: int, tasks: int, baseline: str = "sac", arms=SSPG_ARMS) -> str:
    """One sentence per arm: whether it is behind `baseline` on none of the `tasks` tasks at `step`."""
    found = results(groups, [step], baseline)
    sentences = []
    for arm in arms:
        verdicts = {t.env.split(":")[-1]: verdict(*t.differences[arm][1:]) for t in found if arm in t.differences}
        if not verdicts:
            continue
        behind = [env for env, v in verdicts.items() if v == "behind"]
        if behind:
            sentences.append(
                f"For {arm} the paper's claim does not hold here: it is behind {baseline} on {', '.join(behind)}."
            )
        elif len(verdicts) < tasks:
            sentences.append(
                f"For {arm} the claim is not decided yet: behind on none of the {len(verdicts)} of {tasks} tasks "
                "with a verdict."
            )
        else:
            sentences.append(
                f"For {arm} the paper's claim holds here: it is ahead of or indistinguishable from {baseline} on "
                f"all {tasks} tasks."
            )
    return " ".join(sentences)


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
