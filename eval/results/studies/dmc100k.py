"""DMC-100k: SSPG against SAC on six DMC tasks, each with a learned and a fixed temperature (the 2x2), the
authors' SSPG on two of them, and the precision controls.

Cells: `sweeps/dmc100k.py` and `sweeps/dmc100k_official.py`. Questions, each a verdict table by the
margin rule (`eval.results.verdicts`), every verdict checked at the two evaluations before 100k:
every arm against `sac`, per task and over all six (each as a share of the baseline's progress over the
uniform-random policy); the temperature study's pairs;
what the precision and the compiled update alone do (the controls on cartpole-swingup).
"""

from __future__ import annotations

import os

from eval.results import comparisons as cmp
from eval.results.learners import learner_stats, learners_table
from eval.results.page import RESULTS, Study, campaign, cells_status, costs_table, machines_table, study_cells
from eval.results.published import against_references
from eval.results.reading import study_reading
from eval.results.reference import load_reference
from eval.results.tables import results

NAME = "dmc100k"
SWEEPS = ("dmc100k", "dmc100k_official")
REFERENCE = "eval/results/references/dmc100k.json"
STEP = 100_000
BASELINE = "sac"
NORM = 1000.0  # The most a DMC episode scores: every task's normaliser.
ARMS = ("sspg", "sspg-fixed", "sac-fixed", "sspg:official")  # Held against `sac`.
TEMPERATURE = (  # (question, arm, baseline): the 2x2.
    ("(a) learned alpha", "sspg", "sac"),
    ("(b) fixed alpha 0.2", "sspg-fixed", "sac-fixed"),
    ("round 2's gap", "sspg-fixed", "sac"),
    ("(c) the learned alpha's gain", "sspg", "sspg-fixed"),
    ("SAC's fixed alpha", "sac-fixed", "sac"),
)
CONTROLS = (  # (what it isolates, arm, baseline), on cartpole-swingup.
    ("precision and compilation together", "sac-float32", "sac"),
    ("precision alone", "sac-float32-eager", "sac"),
    ("compilation alone", "sac-float32", "sac-float32-eager"),
)
CONTROL_TASK = "dmc:cartpole-swingup"

PROTOCOL = """\
- Tasks: finger-spin, cartpole-swingup, reacher-easy, cheetah-run, walker-walk, ball_in_cup-catch (state).
- Arms, no per-task tuning: `sspg` (the default: alpha learned from 1.0 toward -|A| on `H(.|s')`),
  `sspg-fixed` (alpha 0.2, the paper's and the authors' setting), `sac` (alpha learned toward -|A|, as
  shipped), `sac-fixed` (SAC at alpha 0.2), `sspg:official` (the authors' exact settings; two tasks).
- Seeds 0-4 trained as one group a cell, 100k steps, 10k uniform random steps first; deterministic
  evaluation (`tanh(mu)`, 10 episodes) every 10k on a separately seeded environment.
- Precision: the first 19 cells ran in bfloat16 on a Xeon with AMX, the rest in float32. A cell keeps its
  precision; rows that cross precisions say so, and the controls below say what precision does.
- Intervals: 95% stratified bootstrap over seeds (rliable) for the tables' means and IQMs; differences use
  Welch t intervals, chosen by a coverage test (the bootstrap covered about 88% at 5 seeds).
- Verdicts: the rule of [verdicts](verdicts.md): margin 10% of the baseline's progress over the uniform-random
  policy at 100k (its return from every cell's random-phase episodes); over tasks, each difference as a share
  of that progress, equal weights, margin 0.1. The reading below says when it was declared.
- Run: `python launch/sweep.py --sweep=sweeps/dmc100k.py --dir=benchmarks/results/dmc100k` and the same
  for `sweeps/dmc100k_official.py`; finished cells are skipped.
"""


NEITHER = 0.05  # Both arms' means under this share of NORM: neither learns there, and its verdict says so.


def _rows(groups, pairs) -> list[cmp.Comparison]:
    envs = sorted({e for e, _ in groups})
    rows = [r for arm, base in pairs for env in envs if (r := cmp.comparison(groups, env, arm, base, STEP))]
    return [_neither(groups, r) for r in rows]


def _neither(groups, row: cmp.Comparison) -> cmp.Comparison:
    """The row marked where both arms score under `NEITHER` of the most an episode scores: its sign says nothing
    about the algorithms there."""
    import dataclasses

    from eval.results.stats import at

    means = [at(groups[row.env, a], STEP).mean() for a in (row.arm, row.baseline)]
    if max(means) < NEITHER * NORM:
        return dataclasses.replace(row, note=f"neither learns: both under {NEITHER * NORM:g}")
    return row


def _over_tasks(groups, pairs) -> list[cmp.Comparison]:
    """Each pair over the tasks both have and the aggregate can hold (the baseline above the random policy);
    the task column names them where they are fewer than six."""
    import dataclasses

    found = []
    for arm, base in pairs:
        both = sorted({e for e, a in groups if a == arm} & {e for e, a in groups if a == base})
        envs = cmp.aggregable(groups, STEP, base, both)
        if len(envs) < 2 or (r := cmp.aggregate_comparison(groups, STEP, arm, base, envs)) is None:
            continue
        if len(envs) < 6:
            r = dataclasses.replace(r, env=f"{r.env} ({', '.join(e.split(':')[-1] for e in envs)})")
        found.append(r)
    return found


def build() -> Study:
    dirs = [os.path.join(RESULTS, n) for n in SWEEPS if os.path.isdir(os.path.join(RESULTS, n))]
    cells = study_cells(*SWEEPS)
    reference = load_reference(REFERENCE)
    groups, tables = campaign(dirs, [STEP], reference, BASELINE, f"{NAME}.png")
    against_sac = [(arm, BASELINE) for arm in ARMS]
    per_task, overall = _rows(groups, against_sac), _over_tasks(groups, against_sac)
    temperature = _rows(groups, [(a, b) for _, a, b in TEMPERATURE])
    temperature_overall = _over_tasks(groups, [(a, b) for _, a, b in TEMPERATURE])
    controls = [r for _, a, b in CONTROLS if (r := cmp.comparison(groups, CONTROL_TASK, a, b, STEP))]
    tasks = results(groups, [STEP], BASELINE)
    machines = machines_table([c.workdir for c in cells])
    body = [
        "## Protocol\n",
        PROTOCOL,
        study_reading(NAME, STEP, study_cells(NAME)),
        cells_status(cells),
        *([f"The machines the finished cells ran on:\n\n{machines}"] if machines else []),
        costs_table(cells),
        "## Each task\n",
        tables,
        f"![DMC-100k curves]({NAME}.png)\n",
        "## Every arm against sac\n",
        cmp.floors_said(groups, sorted({e for e, _ in groups})),
        cmp.table(per_task),
        "Over the tasks (each difference as a share of the baseline's progress over the random policy):\n",
        cmp.table(overall, digits=3),
        "## The temperature study\n",
        "Is SSPG ahead of SAC with the same kind of temperature? (a) and (b) answer it for each kind; round 2's "
        "gap is SSPG at the authors' alpha against SAC as shipped; (c) is what learning alpha gives SSPG; the "
        "last pair is what fixing alpha at 0.2 does to SAC.\n",
        _questions(temperature, TEMPERATURE),
        "Over the tasks (each difference as a share of the baseline's progress over the random policy):\n",
        _questions(temperature_overall, TEMPERATURE, digits=3),
        "## The precision controls (cartpole-swingup)\n",
        _controls(controls),
        "## Our SAC against published SAC\n",
        "A win over a weaker SAC than the published one says less; each figure at 100k.\n",
        against_references(tasks, BASELINE, reference.published),
        "## What the learners report\n",
        learners_table(learner_stats(dirs, STEP), STEP),
    ]
    return Study(
        NAME,
        "DMC-100k: SSPG against SAC, 6 tasks x 5 seeds at 100k",
        _headline(overall, per_task, controls),
        "\n".join(body),
        f"{NAME}.png",
    )


def _questions(rows: list[cmp.Comparison], questions, digits: int | None = None) -> str:
    """The rows grouped under each question's name (a column before the table's own)."""
    named = {(a, b): q for q, a, b in questions}
    table = cmp.table(rows, digits)
    if not table:
        return "No question can be answered yet.\n"
    lines = table.splitlines()
    out = ["| question " + lines[0], "|---" + lines[1]]
    for r, line in zip(rows, lines[2:]):
        out.append(f"| {named[(r.arm, r.baseline)]} " + line)
    return "\n".join(out) + "\n"


def _controls(rows: list[cmp.Comparison]) -> str:
    """The controls' table and what follows from them for every difference that crosses precisions."""
    named = {(a, b): q for q, a, b in CONTROLS}
    if not rows:
        return "No control has reached 100k yet.\n"
    lines = cmp.table(rows).splitlines()
    out = ["| isolates " + lines[0], "|---" + lines[1]]
    out += [f"| {named[(r.arm, r.baseline)]} " + line for r, line in zip(rows, lines[2:])]
    alone = next((r for r in rows if r.arm == "sac-float32-eager" and r.baseline == "sac"), None)
    if alone is None:
        said = (
            "The clean control (`sac-float32-eager`, precision alone) has not run yet, and `sac-float32` differs "
            "from `sac` in precision and compilation at once: a difference that crosses precisions is **not "
            "known to be free of the precision's effect**, and reads as possibly confounded."
        )
    elif alone.verdict.word == "comparable":  # Ahead would be an effect of precision too: only "no effect" reads.
        said = (
            f"Precision alone is comparable ({alone.verdict.shown()}, margin {alone.verdict.margin:.0f}) on "
            "this task: differences that cross precisions are read as they stand here, within that interval; on "
            "other tasks the control does not reach, that is untested."
        )
    else:
        said = (
            f"Precision alone is {alone.verdict.word} ({alone.verdict.shown()}): **differences that cross precisions "
            "are confounded** and answer nothing until both arms run in one precision."
        )
    return "\n".join(out) + "\n\n" + said + "\n"


def _headline(overall: list[cmp.Comparison], per_task: list[cmp.Comparison], controls=()) -> str:
    lines = ["| arm - sac | over the tasks (share of sac's progress) | verdict | per task |", "|---|---|---|---|"]
    for r in overall:
        tasks = [t for t in per_task if t.arm == r.arm]
        lines.append(f"| {r.arm} | {r.verdict.shown(3)} | **{r.verdict.said}** | {cmp.counts(tasks)} |")
    shown = {r.arm for r in overall}
    across = sorted({r.arm for r in per_task if r.arm in shown and r.precisions[0] != r.precisions[1]})
    if across:  # The index says which rows cross precisions and what the one clean control found.
        alone = next((r for r in controls if r.arm == "sac-float32-eager" and r.baseline == "sac"), None)
        found = (
            f"precision alone, on {CONTROL_TASK.split(':')[-1]} (the one control), is **{alone.verdict.word}**, "
            f"{alone.verdict.shown()} (margin {alone.verdict.margin:.0f}); on the other tasks untested"
            if alone
            else "the clean precision control has not run yet"
        )
        verb = "crosses" if len(across) == 1 else "cross"
        lines.append(f"\n{', '.join(f'`{a}`' for a in across)} against `sac` {verb} precisions: {found}.")
    return "\n".join(lines) + "\n"
