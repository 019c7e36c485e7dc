"""DMC-100k under the field's protocol, in float32 (`sweeps/dmc100k_field.py`): `sspg - sac` per task and over the six,
our SAC beside the published DMC figures, and each task's change from the old study (a description of two studies).
"""

from __future__ import annotations

import os

from eval.results import comparisons as cmp
from eval.results.change import change_table
from eval.results.page import RESULTS, Study, campaign, cells_status, costs_table, study_cells
from eval.results.published import against_references
from eval.results.reading import study_reading
from eval.results.reference import load_reference
from eval.results.studies.dmc100k import REFERENCE, STEP
from eval.results.tables import results

NAME = "dmc100k_field"
TITLE = "DMC-100k under the field's protocol, float32: SSPG against SAC"

PROTOCOL = """\
- Tasks: finger-spin, cartpole-swingup, reacher-easy, cheetah-run, walker-walk, ball_in_cup-catch (state).
- Arms: `sspg` and `sac` as shipped, alpha learned toward -|A|; no update before the 10k uniform-random steps end
  (the field's protocol, and the default since the SAC parity study); every cell float32.
- Seeds 0-4 trained as one group a cell, 100k steps; deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k.
- Verdicts: the rule of [verdicts](verdicts.md), declared below before the first cell.
- Run: `python launch/sweep.py --sweep=sweeps/dmc100k_field.py --dir=benchmarks/results/dmc100k_field`.
"""


def _old_groups():
    from eval.plot import find_runs, load_groups

    return load_groups(find_runs([os.path.join(RESULTS, "dmc100k")]))


def build() -> Study:
    cells = study_cells(NAME)
    status = cells_status(cells)
    reading = study_reading(NAME, STEP, cells)
    if not any(os.path.exists(os.path.join(c.workdir, "cell.json")) for c in cells):
        body = "\n".join(["## Protocol\n", PROTOCOL, reading, status])
        return Study(NAME, TITLE, f"{status}No cell has finished yet.\n", body)
    reference = load_reference(REFERENCE)
    groups, tables = campaign([os.path.join(RESULTS, NAME)], [STEP], reference, "sac", f"{NAME}.png")
    envs = sorted({e for e, _ in groups})
    rows = [r for env in envs if (r := cmp.comparison(groups, env, "sspg", "sac", STEP))]
    kept = cmp.aggregable(groups, STEP, "sac", [r.env for r in rows])
    overall = cmp.aggregate_comparison(groups, STEP, "sspg", "sac", kept) if len(kept) >= 2 else None
    claimed = cmp.claim(rows, len({c.env for c in cells}))  # Over every task the sweep declares.
    body = [
        "## Protocol\n",
        PROTOCOL,
        reading,
        status,
        costs_table(cells),
        "## sspg - sac\n",
        cmp.floors_said(groups, envs),
        f"The claim over the six: **{claimed}** ({cmp.family(rows)}).\n",
        cmp.table(rows),
        *(
            [f"Over {len(kept)} tasks (shares of sac's progress over random):\n", cmp.table([overall], 3)]
            if overall
            else []
        ),
        "## Our SAC against published SAC\n",
        against_references(results(groups, [STEP], "sac"), "sac", reference.published),
        "## The change from the old study (`dmc100k`: updates through the random phase, mostly bfloat16)\n",
        change_table(_old_groups(), groups, STEP, ("sspg", "sac"), "dmc100k", NAME),
        "## Each task\n",
        tables,
    ]
    return Study(NAME, TITLE, f"{status}The claim over the six: **{claimed}**.\n", "\n".join(body), f"{NAME}.png")
