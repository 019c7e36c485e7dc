"""A study's reading, declared before its cells: what its page measures and how it reads it, and when.

A sweep file declares its study's reading as `READING`, a dict of `FIELDS`: the metric, the budget, the margin,
the normalisers, the aggregate and the claim rule (words a reader checks the page against; the margin and budget
are numbers the page checks against the code). The commit that declared it is the first commit of the sweep file
that holds `READING =`; the page prints it, how many of the study's cells had landed by then (their `cell.json`
in that commit's tree), and whether every cell ran from code that had that commit (each cell's log names the
commit of each process that ran it). A study whose reading came after its data says so, with the date.
"""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess

from launch.sweeping.grid import Cell
from launch.sweeping.machine import NOT_RECORDED
from launch.sweeping.records import CELL_FILE

FIELDS = ("metric", "budget", "margin", "normalisers", "aggregate", "claim")
_STARTED = re.compile(r"^--- cell started at .*?commit ([0-9a-f]{7,40}|not recorded)", re.MULTILINE)


class ReadingError(ValueError):
    """A declared reading that is incomplete, or that the code reading the study does not follow."""


@dataclasses.dataclass(frozen=True)
class Declared:
    """A reading with the commit that declared it."""

    fields: dict
    commit: str | None  # None: not committed yet (a page generated before its declaration lands).
    date: str | None


def _git(root: str, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", root, *args], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def declared(root: str, sweep_file: str, reading: dict, margin: float, budget: int) -> Declared:
    """The reading of `sweep_file` (relative to `root`) and the commit that declared it.

    Raises:
      ReadingError: a field missing, or a margin or budget other than the code's (`margin`, `budget`).
    """
    missing = [f for f in FIELDS if f not in reading]
    if missing:
        raise ReadingError(f"{sweep_file}: READING lacks {', '.join(missing)}: declare every one of {FIELDS}.")
    if abs(float(reading["margin"]) - margin) > 1e-12 or int(reading["budget"]) != budget:
        raise ReadingError(
            f"{sweep_file}: READING declares margin {reading['margin']} at {reading['budget']} steps, but the page "
            f"reads margin {margin} at {budget}: a reading changes only with a new declaration (and says so)."
        )
    found = _git(root, "log", "--reverse", "--format=%H %cs", "-S", "READING =", "--", sweep_file)
    if not found:
        return Declared(dict(reading), None, None)
    commit, date = found.splitlines()[0].split()
    return Declared(dict(reading), commit, date)


def _landed(root: str, commit: str, cells: list[Cell]) -> int:
    """How many of `cells` had their `cell.json` committed by `commit`."""
    listed = _git(root, "ls-tree", "-r", "--name-only", commit, "--", "benchmarks/results")
    names = set((listed or "").splitlines())
    return sum(os.path.relpath(os.path.join(c.workdir, CELL_FILE), root) in names for c in cells)


def _ran_after(root: str, commit: str, cell: Cell) -> bool | None:
    """Whether every process of `cell` ran code that had `commit`; None where its log names no commit."""
    try:
        with open(cell.log) as f:
            commits = _STARTED.findall(f.read())
    except OSError:
        return None
    if not commits or NOT_RECORDED in commits:
        return None
    for ran in commits:
        if ran != commit and _git(root, "merge-base", "--is-ancestor", commit, ran) is None:
            return False
    return True


def section(root: str, sweep_file: str, reading: Declared, cells: list[Cell]) -> str:
    """The page's "Reading" section: the declared fields, the declaring commit, and how the cells stand to it."""
    lines = ["## Reading\n", f"Declared in `{sweep_file}` (`READING`):\n"]
    lines += [f"- {field}: {reading.fields[field]}" for field in FIELDS]
    done = [c for c in cells if os.path.exists(os.path.join(c.workdir, CELL_FILE))]
    if reading.commit is None:
        lines.append(f"\nNot committed yet: {len(done)} of {len(cells)} cells have finished.\n")
        return "\n".join(lines) + "\n"
    landed = _landed(root, reading.commit, cells)
    when = f"\nDeclared on {reading.date} in commit {reading.commit[:10]}"
    if landed:
        lines.append(
            f"{when}, **after its data**: {landed} of the study's {len(cells)} cells had landed by then, and the rule "
            "was chosen knowing them. Its verdicts are readings of those data, not tests declared before them."
        )
    else:
        lines.append(f"{when}, before any of its cells had landed.")
    ran = [_ran_after(root, reading.commit, c) for c in done]  # A git call a commit: once a cell.
    after, unknown = ran.count(True), ran.count(None)
    lines.append(
        f"Of the {len(done)} finished cells, {after} ran from code that had that commit"
        + (f"; {unknown} ran before cells recorded their commit" if unknown else "")
        + ".\n"
    )
    return "\n".join(lines) + "\n"


def study_reading(name: str, step: int, cells: list[Cell]) -> str:
    """The page section of `sweeps/<name>.py`'s declared reading, checked against the code's margin at `step`."""
    from eval.results.page import ROOT
    from eval.results.verdicts import MARGIN
    from launch.sweeping.sweep_file import load_python_file

    sweep_file = f"sweeps/{name}.py"
    module = load_python_file(sweep_file, "sweep file", sweep_file)
    if not hasattr(module, "READING"):
        return "## Reading\n\nNo reading declared: its verdicts are descriptions.\n"
    return section(ROOT, sweep_file, declared(ROOT, sweep_file, module.READING, MARGIN, step), cells)
