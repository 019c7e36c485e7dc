"""Where each cell of a sweep stands, read from its files alone (`launch/sweep.py --status`).

Nothing is locked or written, so it reads a campaign while its driver runs, from another shell or
another machine sharing the folder. A running cell is told from a stopped one by how long ago its
training log was written, which is all its files say; its rate is read from the run's clock
(`wall_time`) in train.csv, so evaluations are counted in it and a stop between resumes is not.
"""

from __future__ import annotations

import os
import time

from launch.loggers import read_rows
from launch.sweeping import checks, grid, records
from launch.training import checkpoint_files

RATE_WINDOW = 600.0  # Seconds of the run's clock a rate is read over: several episodes, a recent pace.


def describe(cell: grid.Cell, now: float | None = None) -> tuple[str, str]:
    """`(state, line)`: the state is "finished", "damaged" (finished, but its files disagree with its record or its
    arm), "partial" or "not started"; the line says it for `cell`."""
    now = time.time() if now is None else now
    record = records.finished(cell)
    if record is not None:
        difference = checks.config_difference(cell)
        wrong = records.disagreement(cell, record) or (difference and f"its config.json is not its arm's: {difference}")
        if wrong:  # Edited or replaced since it finished: its files no longer say what its record does.
            return "damaged", (
                f"{cell.name}: damaged: {wrong}; restore its files (git checkout, or the copy it came from), or delete "
                "the cell to rerun it."
            )
        seconds = _run_seconds(record)
        cost = f" in {_ago(seconds)}" if seconds is not None else ""  # Short cells in s or min, not "0.0 h".
        return "finished", f"{cell.name}: finished, {record['steps']} steps{cost}."
    saved = checkpoint_files.list_checkpoints(checkpoint_files.checkpoint_dir(cell.workdir))
    trained = _last_training_row(cell)
    if not saved and trained is None:
        return "not started", f"{cell.name}: not started."
    steps, parts = cell.config["num_steps"], []
    if trained is not None:
        step, written, rate = trained
        pace = (
            f"; {rate:.1f} steps/s over the last {_ago(RATE_WINDOW)}, {_ago((steps - step) / rate)} to go"
            if rate
            else ""
        )
        parts.append(f"at step {step} of {steps} (train.csv written {_ago(now - written)} ago{pace})")
    if saved:
        parts.append(f"a rerun resumes it from its checkpoint at step {checkpoint_files.step_of(saved[-1])}")
    else:
        parts.append("no checkpoint yet: a rerun starts it again")
    if not checks.precision_had_here(cell):
        parts.append(f"it began in {cell.config['precision']}, which this machine cannot run")
    return "partial", f"{cell.name}: {'; '.join(parts)}."


def report(cells: list[grid.Cell], now: float | None = None) -> list[str]:
    """A line per cell, then the counts."""
    described = [describe(cell, now) for cell in cells]
    states = ("finished", "damaged", "partial", "not started")
    counts = {state: sum(s == state for s, _ in described) for state in states}
    total = ", ".join(f"{n} {state}" for state, n in counts.items() if n or state != "damaged")
    return [line for _, line in described] + [f"{len(cells)} cells: {total}."]


def _run_seconds(record: dict) -> float | None:
    """The cell's cost across its resumes: `run_seconds`, or in an older record its last evaluation's wall
    time (the same clock; its `seconds` are the last process's alone)."""
    if isinstance(record.get("run_seconds"), (int, float)):
        return float(record["run_seconds"])
    times = [row.get("wall_time") for row in record.get("last_eval") or [] if isinstance(row, dict)]
    times = [t for t in times if isinstance(t, (int, float))]
    return max(times) if times else None


def _last_training_row(cell: grid.Cell) -> tuple[int, float, float | None] | None:
    """The first seed's last training step, when its train.csv was written and its rate in steps per second
    over the last `RATE_WINDOW` of the run's clock (None without two rows that far apart), or None before its
    first episode."""
    path = os.path.join(records.seed_workdirs(cell)[0], "metrics", "train.csv")
    if not os.path.exists(path):
        return None
    rows = read_rows(path)[1]
    if not rows:
        return None
    last = rows[-1]
    return int(float(last["step"])), os.path.getmtime(path), _rate(rows)


def _rate(rows: list[dict[str, str]]) -> float | None:
    """Steps per second between the last row and the latest row at least `RATE_WINDOW` before it on the
    run's clock; None where the run is younger than that or its rows have no clock."""
    try:
        clock = [(float(r["wall_time"]), float(r["step"])) for r in rows]
    except (KeyError, ValueError):
        return None
    end_time, end_step = clock[-1]
    earlier = [(t, s) for t, s in clock if t <= end_time - RATE_WINDOW]
    if not earlier:
        return None
    start_time, start_step = earlier[-1]
    return (end_step - start_step) / (end_time - start_time) if end_step > start_step else None


def _ago(seconds: float) -> str:
    seconds = max(0, int(seconds))
    if seconds < 120:
        return f"{seconds} s"
    return f"{seconds // 60} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"
