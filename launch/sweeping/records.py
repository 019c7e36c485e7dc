"""A sweep folder and its cells' records: which sweep a folder holds (`sweep.json`), each cell's `cell.json`, and
which cells are finished, read from their files alone.

`<dir>/sweep.json` records the sweep's base, overrides and seeds_per_cell; a `--dir` holding a sweep with others is
refused, while a changed grid (envs, arms, seeds) adds cells and leaves the finished ones alone. A cell that ran to
its `num_steps` writes `cell.json` (seconds, CPU, threads, commit); it is finished while its files agree.
"""

from __future__ import annotations

import json
import os
import time
from typing import TYPE_CHECKING, Any

from launch.sweeping.sweep_file import SweepError
from launch.training.resolve import CONFIG_JSON, SEED_DIR

if TYPE_CHECKING:
    from launch.sweeping.grid import Cell

CELL_FILE = "cell.json"  # Written by a cell that ran to its num_steps.

SWEEP_FILE = "sweep.json"


def identity(sweep) -> dict[str, Any]:
    """What makes a sweep the same sweep: its base, overrides but precision, and grouping (not its grid).

    Precision is each cell's own (`saved_precision`): a sweep may move its cells still to run
    to another precision and keep the finished ones.
    """
    values = sweep.to_dict() if hasattr(sweep, "to_dict") else dict(sweep)
    overrides = {k: v for k, v in (values.get("overrides") or {}).items() if k != "precision"}
    mine = {"base": values["base"], "overrides": overrides}
    if values.get("seeds_per_cell", 1) != 1:  # Another grouping lays its cells out elsewhere.
        mine["seeds_per_cell"] = values["seeds_per_cell"]
    return json.loads(json.dumps(mine))


def claim(directory: str, sweep) -> None:
    """Records the sweep in `directory`, or refuses a directory that holds another sweep's cells."""
    path = os.path.join(directory, SWEEP_FILE)
    mine = identity(sweep)
    if os.path.exists(path):
        try:
            with open(path) as f:
                theirs = json.load(f)
        except (OSError, ValueError, UnicodeDecodeError) as error:
            raise SweepError(
                f"{path} is unreadable ({type(error).__name__}); it records which sweep {directory} holds: "
                f"restore it, or rewrite it as {json.dumps(mine, sort_keys=True)} if the cells are this sweep's."
            ) from None
        if isinstance(theirs, dict) and isinstance(theirs.get("overrides"), dict):
            theirs = {**theirs, "overrides": {k: v for k, v in theirs["overrides"].items() if k != "precision"}}
        if theirs != mine:
            raise SweepError(
                f"{directory} holds another sweep's cells (its {SWEEP_FILE}: {theirs}); "
                "choose another --dir, or delete that one to start over."
            )
        return
    if os.path.isdir(directory) and os.listdir(directory):
        raise SweepError(f"{directory} is not empty and holds no {SWEEP_FILE}: choose another --dir.")
    os.makedirs(directory, exist_ok=True)
    with open(path + ".tmp", "w") as f:
        json.dump(mine, f, indent=2, sort_keys=True)
    os.replace(path + ".tmp", path)


def read_record(cell: Cell) -> dict[str, Any] | None:
    """The cell's `cell.json` if it is a record (a dict whose `steps` is an integer), else None."""
    try:
        with open(os.path.join(cell.workdir, CELL_FILE)) as f:
            record = json.load(f)
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    steps = record.get("steps") if isinstance(record, dict) else None
    return record if isinstance(steps, int) and not isinstance(steps, bool) else None


def set_aside_bad_records(cells: list[Cell], warn) -> None:
    """Renames each `cell.json` that is not a record (cut, garbled, of another shape) aside, telling `warn`:
    the cell then reruns, resuming from its checkpoint, and writes its record anew."""
    for cell in cells:
        path = os.path.join(cell.workdir, CELL_FILE)
        if os.path.exists(path) and read_record(cell) is None:
            aside = f"{path}.unreadable-{int(time.time())}"
            os.replace(path, aside)
            warn(f"warning: {path} is not a cell record; moved to {aside}, and the cell resumes to rewrite it.")


def seed_workdirs(cell: Cell) -> list[str]:
    """Where each of the cell's seeds writes its metrics (the cell's workdir for one seed)."""
    if len(cell.seeds) == 1:
        return [cell.workdir]
    return [os.path.join(cell.workdir, SEED_DIR.format(s)) for s in cell.seeds]


def finished(cell: Cell) -> dict[str, Any] | None:
    """The cell's record if the cell ran to its `num_steps` and its files agree, else None.

    Agreeing: a record of at least `num_steps`, the cell's `config.json`, and each seed's
    `config.json` and `metrics/eval.csv` whose last row is at `num_steps` or later. A cell whose
    files were deleted or cut is not finished, so it reruns (from its checkpoint, if one is left).
    """
    from launch.loggers import read_rows

    record = read_record(cell)
    steps = cell.config["num_steps"]
    if record is None or record["steps"] < steps or not os.path.exists(os.path.join(cell.workdir, CONFIG_JSON)):
        return None
    for where in seed_workdirs(cell):
        eval_csv = os.path.join(where, "metrics", "eval.csv")
        if not os.path.exists(os.path.join(where, CONFIG_JSON)) or not os.path.exists(eval_csv):
            return None
        rows = read_rows(eval_csv)[1]
        if not rows or int(float(rows[-1]["step"])) < steps:
            return None
    return record


def disagreement(cell: Cell, record: dict[str, Any]) -> str | None:
    """What in a finished cell's files disagrees with its record, or None: each seed's last evaluation in
    `metrics/eval.csv` must be the one `cell.json` recorded when the cell finished (the CSV's 6 significant
    digits), so an evaluation edited, replaced or copied from elsewhere since is named, not read."""
    from launch.loggers import read_rows

    recorded = record.get("last_eval")
    if not isinstance(recorded, list) or len(recorded) != len(cell.seeds):
        return None  # An older record, without its evaluations: nothing to hold the files to.
    for seed, where, saved in zip(cell.seeds, seed_workdirs(cell), recorded):
        rows = read_rows(os.path.join(where, "metrics", "eval.csv"))[1]
        try:
            step, mean = int(saved["step"]), float(f"{saved['eval_return_mean']:.6g}")
        except (KeyError, TypeError, ValueError):
            return None  # An older record's evaluation (its clock only): nothing to hold the files to.
        last = rows[-1] if rows else {}
        if int(float(last.get("step", -1))) != step or float(last.get("eval_return_mean", "nan")) != mean:
            return (
                f"seed {seed}'s metrics/eval.csv ends at step {last.get('step')} with {last.get('eval_return_mean')}, "
                f"where cell.json recorded {mean:g} at step {step}"
            )
    return None


def saved_precision(workdir: str) -> str | None:
    """The precision of the run a cell's folder already holds (finished or not), or None.

    A cell keeps it whatever the sweep now asks: a rerun never mixes precisions inside a cell,
    and a finished cell is reused as it ran (tables say which precision each row ran in).
    """
    from agents.precision import PRECISIONS

    try:
        with open(os.path.join(workdir, CONFIG_JSON)) as f:
            saved = json.load(f).get("precision")
    except (OSError, ValueError, UnicodeDecodeError, AttributeError):
        return None
    return saved if saved in PRECISIONS else None
