"""Gymnasium MuJoCo v5: the paper's claim, SSPG against SAC, at 100k steps (`sweeps/gym100k.py`; 300k's sweep,
`sweeps/gym300k.py`, has its own section once it has cells).

The paper's sentence, "SSPG performs comparably or outperforms SAC in all environments", is about its
Figure 1: Ant, Hopper, Reacher, Swimmer, Walker2d and Humanoid (`PAPER_TASKS`). Per task it holds for an
arm where the margin rule says ahead or comparable; over the tasks it holds where it holds on every one
of them. HalfCheetah is in the paper's Table 1 only, with no SAC row: it stays in the tables, labelled
as outside the claim.
"""

from __future__ import annotations

import os

from eval.plot import agent_label, find_runs
from eval.results import comparisons as cmp
from eval.results.learners import learner_stats, learners_table
from eval.results.page import RESULTS, Study, campaign, cells_status, machines_table, study_cells
from eval.results.published import against_references
from eval.results.reference import load_reference
from eval.results.stats import MIN_SEEDS, at
from eval.results.tables import results
from eval.results.training import last_training_returns, random_returns, training_comparisons, training_table

REFERENCE = "eval/results/references/gym.json"
BASELINE = "sac"
ARMS = ("sspg", "sspg-fixed")  # Held against sac: our default (learned alpha) and the paper's (alpha 0.2).
PAPER_TASKS = ("gym:Ant-v5", "gym:Hopper-v5", "gym:Reacher-v5", "gym:Swimmer-v5", "gym:Walker2d-v5", "gym:Humanoid-v5")
EVERY = 10_000

PROTOCOL = """\
- Tasks: Gymnasium MuJoCo v5. The paper's Figure 1 (its claim): Ant, Hopper, Reacher, Swimmer, Walker2d,
  Humanoid. HalfCheetah (its Table 1 only, no SAC row) is shown, outside the claim.
- Arms, no per-task tuning: `sspg` (the default: alpha learned toward -|A| on `H(.|s')`), `sspg-fixed`
  (alpha 0.2, the paper's and the authors' setting, made for Gym's reward scale; on Humanoid too, where the
  authors use 0.1), `sac` (as shipped).
- Seeds 0-4 trained as one group a cell, float32, {budget} steps, 10k uniform random steps first (with
  updates from step 257, as the paper's Algorithm 1); deterministic evaluation (`tanh(mu)`, 10 episodes)
  every 10k steps on a separately seeded environment.{early}
- Published SAC figures and the aggregate's normalisers: SimbaV2's SAC baseline on Gym **v4** (the same
  robots; v5 fixes bugs and changes some defaults), the mean of 10 seeds at the step shown
  (`eval/results/references/gym.json` says where each figure comes from). Reacher and Swimmer are not in
  SimbaV2's baseline: the claim's aggregate divides their differences by the range the arms learned over (the
  best arm's mean at the budget less the uniform-random policy's return, its episodes in the first 10k steps);
  the per-task tables' aggregate leaves them out.
- Verdicts: the margin rule (10% of the size of sac's mean at the budget; over tasks, the mean of the tasks'
  margins, each divided by its normaliser),
  each checked at the two evaluations before; see [verdicts](verdicts.md).
- Run: `python launch/sweep.py --sweep=sweeps/{name}.py --dir=benchmarks/results/{name}`.
"""


def build(name: str = "gym100k", steps: tuple[int, ...] = (100_000,)) -> Study:
    step = steps[-1]
    budget = f"{step // 1000}k"
    directory = os.path.join(RESULTS, name)
    cells = study_cells(name)
    title = f"Gymnasium MuJoCo v5 at {budget}: the paper's claim, SSPG against SAC"
    early = " At 100k this tests the claim early in training only: the paper's curves run past 300k." * (
        step == 100_000
    )
    protocol = PROTOCOL.format(budget=budget, early=early, name=name)
    status = cells_status(cells)
    if not any(os.path.exists(os.path.join(c.workdir, "cell.json")) for c in cells):
        body = "\n".join(["## Protocol\n", protocol, status])
        return Study(name, title, f"{status}No cell has finished yet.\n", body)
    reference = load_reference(REFERENCE)
    groups, tables = campaign([directory], list(steps), reference, BASELINE, f"{name}.png")
    envs = sorted({e for e, _ in groups})
    rows = [r for arm in ARMS for env in envs if (r := cmp.comparison(groups, env, arm, BASELINE, step))]
    paper = [e for e in PAPER_TASKS if len(at(groups.get((e, BASELINE), []), step))]  # sac's cells: a baseline.
    runs = find_runs([directory])
    norms, how = normalisers(groups, step, reference.normalise, paper, random_returns(runs))
    overall = {arm: r for arm in ARMS if (r := _aggregate(groups, step, arm, norms, paper))}
    returns = last_training_returns(runs, step, agent_label)
    training = training_comparisons(runs, step, EVERY, agent_label, ARMS, BASELINE)
    default = [r for env in envs if (r := cmp.comparison(groups, env, "sspg", "sspg-fixed", step))]
    machines = machines_table([c.workdir for c in cells])
    claim = _claim_table(rows, overall, frozenset(key for key, seeds in groups.items() if len(at(seeds, step))))
    published = reference.training[0] if reference.training else None
    body = [
        "## Protocol\n",
        protocol,
        status,
        *([f"The machines the finished cells ran on:\n\n{machines}"] if machines else []),
        "## Each task\n",
        tables,
        f"![Gymnasium curves]({name}.png)\n",
        "## The paper's claim\n",
        claim,
        "Each task, each arm against sac:\n",
        cmp.table(_outside(rows)),
        f"Over the paper's tasks where sac has cells ({', '.join(e.split(':')[-1] for e in paper)}; an arm over "
        f"those it has cells on too, named where fewer; each task's difference divided by its normaliser: {how}):\n",
        cmp.table([r for r, _ in overall.values()], digits=3),
        "## Our SAC against published SAC\n",
        "A claim against a weaker SAC than the field's says less; the SAC parity study "
        "([sac_parity](sac_parity.md)) measures a peer on this protocol.\n",
        against_references(results(groups, [step], BASELINE), BASELINE, reference.published),
        "## The paper's metric: the last training episode\n",
        f"Each seed's last training episode ending by {budget} (mean ± sample std over seeds, their number in "
        "brackets), beside the paper's Table 1 (Gym **v2**, at a budget it does not state: where ours stand, "
        "not who wins). Training acts on the policy's samples, evaluation on `tanh(mu)`, so the two can "
        "disagree.\n",
        training_table(returns, published, [a for a in (*ARMS, BASELINE) if any(a in v for v in returns.values())]),
        "By the same rule:\n",
        cmp.table(_outside(training)),
        "## Our default against the paper's setting\n",
        "`sspg` (alpha learned) minus `sspg-fixed` (alpha 0.2), by the same rule:\n",
        cmp.table(_outside(default)),
        "## What the learners report\n",
        learners_table(learner_stats([directory], step), step),
    ]
    return Study(name, title, claim, "\n".join(body), f"{name}.png")


def normalisers(
    groups, step: int, reference: dict[str, float], envs: list[str], random: dict[str, float]
) -> tuple[dict[str, float], str]:
    """Each task's normaliser for the claim over tasks, and a line saying which rule gave each.

    Where the reference has the task (SimbaV2's v4 SAC at 300k): its score. Where it does not (Reacher and Swimmer
    are not in SimbaV2's baseline): the range this study's arms learned over, the best arm's mean at the budget
    less the uniform-random policy's return (`random`: its mean episode in the task's logs). Reacher's returns are
    negative and near zero at their best, so dividing by a return (sac's, or the best arm's) would not give a
    scale. A task sac has not run, with no random episodes, or whose best arm is not above random gets none (it
    cannot be in the aggregate, and the line says so)."""
    norms, said = {}, []
    for env in envs:
        name = env.split(":")[-1]
        if env in reference:
            norms[env] = reference[env]
            said.append(f"{name} {reference[env]:g} (the reference)")
            continue
        if not len(at(groups.get((env, BASELINE), []), step)):
            said.append(f"{name} none yet (no reference figure, and sac has no cells)")
            continue
        if env not in random:
            said.append(f"{name} none (no reference figure, and no uniform-random episodes in its logs)")
            continue
        means = [v.mean() for (e, _), seeds in groups.items() if e == env and len(v := at(seeds, step)) >= MIN_SEEDS]
        best = max(means, default=random[env])
        if best - random[env] <= 0:
            said.append(f"{name} none (no reference figure, and no arm is above the uniform-random policy)")
            continue
        norms[env] = best - random[env]
        said.append(
            f"{name} {best - random[env]:.3g} (no reference figure: the best arm's mean, {best:.3g}, less the "
            f"uniform-random policy's, {random[env]:.3g})"
        )
    return norms, "; ".join(said)


def _aggregate(
    groups, step: int, arm: str, norms: dict[str, float], paper: list[str]
) -> tuple[cmp.Comparison, int] | None:
    """`arm - sac` over the paper's tasks where both have cells at `step`, and how many tasks that is, so an arm
    still running a task sac has finished keeps its aggregate over the rest; its task column names them where they
    are fewer than sac's."""
    import dataclasses

    mine = [e for e in paper if len(at(groups.get((e, arm), []), step))]
    if len(mine) < 2:
        return None  # One task is its own row, not an aggregate.
    found = cmp.aggregate_comparison(groups, step, arm, BASELINE, norms, mine)
    if found is None:
        return None
    if mine != paper:
        found = dataclasses.replace(found, env=f"{found.env} ({', '.join(e.split(':')[-1] for e in mine)})")
    return found, len(mine)


def _outside(rows: list[cmp.Comparison]) -> list[cmp.Comparison]:
    """Rows with a task outside the paper's claim labelled as such."""
    import dataclasses

    return [r if r.env in PAPER_TASKS else dataclasses.replace(r, env=r.env + " (outside the claim)") for r in rows]


def _verdict_cell(row: cmp.Comparison | None, arm_finished: bool) -> str:
    """One task's cell in the claim table: its verdict, or why it has none."""
    if row is None:
        return "no sac cells yet" if arm_finished else "no cells"
    return row.verdict.word + ("" if row.steady else " (unsteady)")


def _claim_table(
    rows: list[cmp.Comparison], overall: dict[str, tuple[cmp.Comparison, int]], finished: frozenset = frozenset()
) -> str:
    """Per arm: each paper task's verdict, the claim over the paper's tasks, and over them in aggregate.

    `finished` holds the `(task, arm)` pairs with seeds at the budget, so a task the arm has finished and sac has
    not reads as waiting on sac rather than as having no cells."""
    names = [e.split(":")[-1] for e in PAPER_TASKS]
    lines = [
        "| arm - sac | " + " | ".join(names) + " | the claim over the paper's 6 | over its tasks with cells |",
        "|---" * (len(names) + 3) + "|",
    ]
    for arm in ARMS:
        mine = {r.env: r for r in rows if r.arm == arm}
        if not mine:
            continue
        cells = [_verdict_cell(mine.get(e), (e, arm) in finished) for e in PAPER_TASKS]
        claimed = cmp.claim([mine[e] for e in PAPER_TASKS if e in mine], len(PAPER_TASKS))
        agg, tasks = overall.get(arm, (None, 0))
        overall_word = f"{agg.verdict.word} ({agg.verdict.shown(3)}) over {tasks}" if agg else "-"
        lines.append(f"| {arm} | " + " | ".join(cells) + f" | **{claimed}** | {overall_word} |")
    lines.append(
        "\nA task's verdict is the margin rule's at the budget; `(unsteady)`: one of the two evaluations before it "
        "gives another (the table below has their numbers). The claim holds only where every one of the six "
        "tasks is ahead or comparable."
    )
    return "\n".join(lines) + "\n"
