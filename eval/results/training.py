"""The paper's own metric: the return of each seed's last training episode by a budget (train.csv), beside a
paper's table and read by the same rule as the evaluations.

Training episodes act on the policy's samples and evaluation on `tanh(mu)`, so the two metrics can disagree.
"""

from __future__ import annotations

import functools
import os

import numpy as np

from eval.results.comparisons import LOOKBACK, Comparison, compare, row
from eval.results.numbers import mean_sd, plus_minus
from eval.results.reference import Published

EPISODE = 1000  # The longest episode: a seed's last episode by a budget must end within this many steps of it.


def episodes(run: str) -> tuple[dict | None, list[dict[str, str]]]:
    """A run's config and its train.csv rows, one an episode, in order; `[]` without a train.csv (read once while
    the files are unchanged: every table of a page reads the same runs; callers do not change what it returns)."""
    stamp = tuple(_stamp(os.path.join(run, *p)) for p in (("config.json",), ("metrics", "train.csv")))
    return _episodes(run, stamp)


def _stamp(path: str) -> tuple[int, int] | None:
    try:
        found = os.stat(path)
    except OSError:
        return None
    return found.st_mtime_ns, found.st_size


@functools.lru_cache(maxsize=4096)
def _episodes(run: str, stamp) -> tuple[dict | None, list[dict[str, str]]]:
    from launch.training.resolve import read_config_json

    path = os.path.join(run, "metrics", "train.csv")
    if stamp[1] is None:
        return read_config_json(run), []
    from eval.plot import read_columns, returns_of

    rows = [r for r in read_columns(path, ("step", "episode_return")) if r["episode_return"] != ""]
    returns_of(rows, "episode_return", path)  # The paper's metric is these rows: a NaN would be a table's number.
    return read_config_json(run), rows


def last_episode(rows: list[dict[str, str]], step: int) -> dict[str, str] | None:
    """The row of the last episode ending by `step`; None where it ends more than `EPISODE` steps before `step`
    (a seed short of the budget), so every table reads a budget by one rule."""
    by = [r for r in rows if int(float(r["step"])) <= step]
    return by[-1] if by and int(float(by[-1]["step"])) >= step - EPISODE else None


def last_training_returns(runs: list[str], step: int, label) -> dict[str, dict[str, np.ndarray]]:
    """`{env: {arm: [seeds]}}`: each seed's return of its last training episode ending by `step` (`last_episode`:
    a seed short of the budget is left out). `label(config)` names a run's arm."""
    out: dict[str, dict[str, list[float]]] = {}
    for run in runs:
        config, rows = episodes(run)
        if config and (last := last_episode(rows, step)):
            out.setdefault(config["env"], {}).setdefault(label(config), []).append(float(last["episode_return"]))
    return {env: {arm: np.asarray(v) for arm, v in arms.items()} for env, arms in out.items()}


def training_table(scores: dict[str, dict[str, np.ndarray]], paper: Published | None, arms: list[str]) -> str:
    """Our last training episodes (mean ± sample std over seeds, ddof 1, and how many) beside the paper's table."""
    head = ["task", *([f"{paper.agent} ({paper.spread})"] if paper else []), *arms]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for env in sorted(scores):
        row = [env]
        if paper:
            mean, spread = paper.scores.get(env, (None, None))
            row.append("-" if mean is None else plus_minus(mean, spread))
        for arm in arms:
            v = scores[env].get(arm)
            if v is None:
                row.append("-")
            else:
                row.append(mean_sd(v))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def training_comparisons(
    runs: list[str], step: int, every: int, label, arms: tuple[str, ...], baseline: str, floors: dict[str, float | None]
) -> list[Comparison]:
    """Each arm's last-training-episode return minus `baseline`'s per task at `step`, by the margin rule, with the
    same metric `LOOKBACK` evaluation intervals (`every`) earlier as its steadiness. `floors`: each task's
    random-policy return (`comparisons.floor`), the margins' origin as on the evaluations' tables."""
    now = last_training_returns(runs, step, label)
    earlier = {s: last_training_returns(runs, s, label) for s in range(step - LOOKBACK * every, step, every) if s > 0}
    rows = []
    for env in sorted(now):
        for arm in arms:
            a, b = now[env].get(arm), now[env].get(baseline)
            if a is None or b is None:
                continue
            before = []
            for s, returns in earlier.items():
                x, y = returns.get(env, {}).get(arm), returns.get(env, {}).get(baseline)
                if x is not None and y is not None and (v := compare(x, y, floors.get(env))) is not None:
                    before.append((s, v))
            if (found := row(env, arm, baseline, step, a, b, before, floor=floors.get(env))) is not None:
                rows.append(found)
    return rows
