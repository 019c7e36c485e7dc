"""What every campaign page says of its cells: how many are finished, in which precision, and on what machine.

A study's cells are its sweep files' cells under `benchmarks/results/<name>/`; each finished cell's
`cell.json` records the machine it ran on (`launch.sweeping.machine`; older cells the CPU only, or
nothing, which the table says as "not recorded").
"""

from __future__ import annotations

import collections
import dataclasses
import json
import os

from launch.sweeping.grid import Cell, expand
from launch.sweeping.machine import NOT_RECORDED
from launch.sweeping.records import CELL_FILE, disagreement, finished, saved_precision
from launch.sweeping.sweep_file import load_python_file

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # eval/results/ -> the project.
RESULTS = os.path.join(ROOT, "benchmarks", "results")
PAGES = os.path.join(ROOT, "docs", "results")


class ResultsError(ValueError):
    """A committed study's logs that a page cannot be generated from without losing or hiding something."""


def study_cells(*names: str) -> list[Cell]:
    """Every cell of `sweeps/<name>.py` under `benchmarks/results/<name>/`, for each name (runnable here or not).

    Raises:
      ResultsError: a committed cell whose record says finished but whose files do not agree (a deleted or cut
        log, an unreadable `cell.json`), or a folder of an arm the study does not declare.
    """
    cells = []
    for name in names:
        module = load_python_file(f"sweeps/{name}.py", "sweep file", f"sweeps/{name}.py")
        found = expand(module.get_config(), os.path.join(RESULTS, name), check=False)
        _check_committed(os.path.join(RESULTS, name), found, getattr(module, "PEERS", ()))
        cells += found
    return cells


def _check_committed(directory: str, cells: list[Cell], peers=()) -> None:
    """Refuses, in one line naming the file, what would change a page without a word. `peers`: arms another
    runner writes beside the sweep's cells (the sweep file's `PEERS`), which a page reads too."""
    declared = {tuple(os.path.relpath(c.workdir, directory).split(os.sep)[:2]) for c in cells}
    if os.path.isdir(directory):
        for env in sorted(os.listdir(directory)):
            if not os.path.isdir(os.path.join(directory, env)):
                continue
            for arm in sorted(os.listdir(os.path.join(directory, env))):
                if (env, arm) not in declared and arm not in peers and os.path.isdir(os.path.join(directory, env, arm)):
                    raise ResultsError(
                        f"{relative(os.path.join(directory, env, arm))} is not a cell of its study's sweep file (an "
                        "arm or task it does not declare): declare it in the sweep file, or remove the folder."
                    )
    for cell in cells:
        record = os.path.join(cell.workdir, CELL_FILE)
        if not os.path.exists(record):
            continue
        ran = finished(cell)
        if ran is None:
            raise ResultsError(
                f"{relative(record)} says the cell ran, but its files do not agree (an unreadable record, or a seed's "
                "config.json or metrics/eval.csv missing or cut before the budget): restore them from git, or remove "
                "the cell to rerun it; no page is written from it as it is."
            )
        if wrong := disagreement(cell, ran):  # An evaluation edited since it finished would change a page silently.
            raise ResultsError(
                f"{relative(cell.workdir)}: {wrong}: restore its files from git, or remove the cell to rerun it; no "
                "page is written from it as it is."
            )


def cells_status(cells: list[Cell]) -> str:
    """How many of a study's cells are finished, and in which precisions they ran (a line)."""
    done = [cell for cell in cells if finished(cell) is not None]
    seeds = sorted({len(cell.seeds) for cell in cells})
    what = f"{' or '.join(map(str, seeds))} seed{'s' if seeds != [1] else ''}"
    kinds = collections.Counter(saved_precision(cell.workdir) or "an unknown precision" for cell in done)
    precisions = ", ".join(f"{n} in {p}" for p, n in sorted(kinds.items(), key=lambda item: (-item[1], item[0])))
    return f"Cells finished: {len(done)} of {len(cells)} (a cell is one task x arm x {what}" + (
        f"; {precisions}).\n" if precisions else ").\n"
    )


def machine_of(workdir: str) -> tuple[str, str, str]:
    """`(cpu, torch, threads)` from a finished cell's `cell.json`, each `NOT_RECORDED` where it is not there."""
    try:
        with open(os.path.join(workdir, CELL_FILE)) as f:
            record = json.load(f)
    except (OSError, ValueError):
        record = {}
    return tuple(str(record.get(k, NOT_RECORDED)) for k in ("cpu", "torch", "threads"))


def machines_table(workdirs: list[str]) -> str:
    """The machines finished cells ran on, with how many cells each (a table), or "" where all are alike."""
    by = collections.Counter(machine_of(w) for w in workdirs if os.path.exists(os.path.join(w, CELL_FILE)))
    if len(by) < 2:
        return ""
    lines = ["| CPU | torch | threads | cells |", "|---|---|---|---|"]
    for (cpu, torch, threads), n in sorted(by.items(), key=lambda item: (-item[1], item[0])):
        lines.append(f"| {cpu} | {torch} | {threads} | {n} |")
    return "\n".join(lines) + "\n"


def costs_table(cells: list[Cell]) -> str:
    """What the finished cells cost, from their `cell.json`: per CPU, thread count and cells run at once, how many
    cells, the median run clock (`run_seconds`, across resumes; older records: the last process's `seconds`) and
    steps a second; and a rule of thumb for planning, from the most common layout."""
    import statistics

    by: dict[tuple[str, str, str], list[tuple[float, int]]] = collections.defaultdict(list)
    for cell in cells:
        record = finished(cell)
        if record is None:
            continue
        seconds = record.get("run_seconds") or record.get("seconds")
        if not isinstance(seconds, (int, float)) or seconds <= 0:
            continue
        key = tuple(str(record.get(k, NOT_RECORDED)) for k in ("cpu", "threads", "concurrent"))
        by[key].append((float(seconds), int(record["steps"])))
    if not by:
        return ""
    head = "| CPU | threads | cells at once | cells | median hours a cell | median steps a second a cell |"
    lines = [head, "|---|---|---|---|---|---|"]
    ordered = sorted(by.items(), key=lambda item: (-len(item[1]), item[0]))
    for (cpu, threads, concurrent), runs in ordered:
        hours = statistics.median(s for s, _ in runs) / 3600
        rate = statistics.median(n / s for s, n in runs)
        lines.append(f"| {cpu} | {threads} | {concurrent} | {len(runs)} | {hours:.1f} | {rate:.1f} |")
    # The layout a planner would reuse: the most common one whose threads are recorded, where any is.
    (cpu, threads, concurrent), runs = next((g for g in ordered if g[0][1] != NOT_RECORDED), ordered[0])
    layout = "".join(
        [
            f", {threads} thread{'s' if threads != '1' else ''} a cell" if threads != NOT_RECORDED else "",
            f", {concurrent} at once" if concurrent != NOT_RECORDED else "",
        ]
    )
    thumb = (
        f"For planning: about {statistics.median(s for s, _ in runs) / 3600:.1f} h a cell on {cpu}{layout} (the "
        f"median of that row's {len(runs)} cell{'s' if len(runs) != 1 else ''}); another machine or load moves it.\n"
    )
    return (
        "What the finished cells cost (their `cell.json`: `run_seconds`, the run's clock across resumes; a record "
        "older than that field gives its last process's seconds, short for a resumed cell; cells at once is the "
        "driver's limit, not recorded before it was, when the campaigns ran two at a time at one thread and one "
        "alone at two; seconds compare only across like machines and loads):\n\n" + "\n".join(lines) + "\n\n" + thumb
    )


def relative(path: str) -> str:
    """`path` from the project's root, as pages cite it (no machine's paths)."""
    return os.path.relpath(path, ROOT)


@dataclasses.dataclass(frozen=True)
class Study:
    """A campaign's page: its own generated page (`body`), and what the index shows of it (`headline`)."""

    name: str  # docs/results/<name>.md
    title: str
    headline: str  # Markdown for RESULTS.md: the verdicts in a small table, or where the campaign stands.
    body: str  # Markdown of the page, after its title.
    figure: str | None = None  # The figure's file name beside the page, if it has one.


def campaign(dirs: list[str], steps: list[int], reference, baseline: str, figure_name: str):
    """What a campaign's page starts with, from its cells' logs: `(groups, tasks' tables, the figure's name)`;
    the figure is drawn into `docs/results/<figure_name>` (its bands at the largest of `steps`)."""
    from eval.plot import find_runs, load_groups
    from eval.results.figures import figure
    from eval.results.tables import tables

    groups = load_groups(find_runs(dirs))
    os.makedirs(PAGES, exist_ok=True)
    figure(groups, os.path.join(PAGES, figure_name), reference, max(steps))
    return groups, tables(groups, steps, reference, baseline).replace("### ", "#### ")
