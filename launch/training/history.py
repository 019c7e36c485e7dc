"""What a resumed run finds of its own history: each seed's saved evaluations, and the rows lost between runs.

A checkpoint at step S promises an evaluation row at every `eval_every` up to S and training rows up to
about S, one an episode, numbered without a gap; a `metrics/` deleted, emptied or cut in the middle since would
otherwise resume silently with a gap. The gap is
said in one line per file, naming the rows that are missing; the run goes on (the weights are whole).
"""

from __future__ import annotations

import os
from typing import Any

from launch.loggers import read_rows


def _rows(path: str) -> list[dict[str, str]]:
    return read_rows(path)[1] if os.path.exists(path) else []


def saved_evaluations(seed_workdirs: list[str]) -> list[dict[str, Any]]:
    """Each seed's last row of `metrics/eval.csv`, as numbers; empty unless every seed has one."""
    rows = []
    for where in seed_workdirs:
        found = _rows(os.path.join(where, "metrics", "eval.csv"))
        if not found:
            return []
        rows.append({k: int(float(v)) if k in ("step", "eval_episodes") else float(v) for k, v in found[-1].items()})
    return rows


def gaps(
    cfg: dict[str, Any], seed_workdirs: list[str], step: int, episode: int, next_eval: int | None = None
) -> list[str]:
    """One line per metrics file whose saved rows end before the checkpoint's `step` (`episode`: the longest an
    episode runs, in steps), naming the rows that are missing.

    `next_eval` is the checkpoint's next evaluation step: one still due at `step` (a stop interrupted it, and the
    resumed run makes it first) was never written, so it is not missing.
    """
    said = []
    every = cfg["eval_every"]
    last_done = step if not next_eval else min(step, next_eval - 1)
    for where in seed_workdirs:
        path = os.path.join(where, "metrics", "eval.csv")
        have = {int(float(r["step"])) for r in _rows(path)}
        due = [s for s in range(every, last_done + 1, every) if s not in have] if every else []
        if due:
            which = f"step {due[0]}" if len(due) == 1 else f"steps {due[0]} to {due[-1]} ({len(due)} evaluations)"
            said.append(
                f"warning: {path} has no rows for {which}, though the checkpoint is at step {step}: that history "
                "was lost (deleted or emptied since); training goes on and writes its rows from here."
            )
        path = os.path.join(where, "metrics", "train.csv")
        rows = _rows(path)
        missing = _missing_episodes(rows)
        if missing:  # Rows cut from the middle: the episode counter, one a row, skips them.
            first, last_missing, count = missing
            which = f"episode {first}" if count == 1 else f"episodes {first} to {last_missing} ({count} missing)"
            said.append(
                f"warning: {path} has no rows for {which}, before the checkpoint's step {step}: that history was "
                "lost (deleted since); training goes on and writes its rows from here."
            )
        last = int(float(rows[-1]["step"])) if rows else 0
        if step - last > episode:
            since = f"ends at step {last}" if rows else "has no rows"
            said.append(
                f"warning: {path} {since}, though the checkpoint is at step {step}: the training rows of steps "
                f"{last + 1} to {step} were lost (deleted or emptied since); training goes on and writes its rows "
                "from here."
            )
    return said


def _missing_episodes(rows: list[dict[str, str]]) -> tuple[int, int, int] | None:
    """The first and last episode numbers absent between train.csv's first and last rows, and how many."""
    try:
        episodes = sorted({int(float(r["episode"])) for r in rows if r.get("episode") not in (None, "")})
    except ValueError:
        return None
    if len(episodes) < 2:
        return None
    gaps = sorted(set(range(episodes[0], episodes[-1] + 1)) - set(episodes))
    return (gaps[0], gaps[-1], len(gaps)) if gaps else None


def evaluation_row(step: int, returns, wall_time: float) -> dict[str, Any]:
    """The `eval` stream's row for the returns of one evaluation."""
    return {
        "step": step,
        "eval_return_mean": float(returns.mean()),
        "eval_return_std": float(returns.std()),
        "eval_episodes": len(returns),
        "wall_time": wall_time,
    }
