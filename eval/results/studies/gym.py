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
from eval.results.page import RESULTS, Study, campaign, cells_status, costs_table, machines_table, study_cells
from eval.results.published import against_references
from eval.results.reading import study_reading
from eval.results.reference import load_reference
from eval.results.stats import MIN_SEEDS, at
from eval.results.tables import results
from eval.results.training import last_training_returns, training_comparisons, training_table
from sweeps.gym100k import PAPER_TASKS

REFERENCE = "eval/results/references/gym.json"
BASELINE = "sac"  # The per-task tables' baseline.
# Claims are read at one temperature rule only: the paper's pair (alpha 0.2 on both) and our defaults' (both learned).
PAIRS = {"the paper's pair": ("sspg-fixed", "sac-fixed"), "our defaults' pair": ("sspg", "sac")}
CROSSING = (("sspg-fixed", "sac"),)  # Crosses temperature rules: shown, labelled, in no claim.
TEMPERATURE = (("sac-fixed", "sac"), ("sspg-fixed", "sspg"))  # The temperature alone, on each algorithm.
EVERY = 10_000

PAPER_TASKS_SAID = ", ".join(e.split(":")[-1].removesuffix("-v5") for e in PAPER_TASKS)
LEARNED_ARMS = "`sspg` and `sac` as shipped (alpha learned toward -|A|, on `H(.|s')` for SSPG)"
FIXED_ARMS = (
    "`sspg-fixed` and `sac-fixed` (alpha fixed at 0.2, the paper's and the authors' setting, made for Gym's reward\n"
    "  scale; on Humanoid too, where the authors use 0.1)"
)
REST = """\
  deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k steps on a separately seeded environment.{early}
- {claims}
- Verdicts: the rule of [verdicts](verdicts.md) (Welch t intervals; margin 10% of the baseline's progress over
  the uniform-random policy, whose return is every cell's random-phase episodes), each checked at the two
  evaluations before. Published SAC figures (SimbaV2's SAC on Gym **v4**, 10 seeds) stand in "against the
  field" only, in no normaliser.
- Run: `python launch/sweep.py --sweep=sweeps/{name}.py --dir=benchmarks/results/{name}`.
"""
OLD_UPDATES = "with updates from step 257 on, as the paper's Algorithm 1"
FIELD_UPDATES = "no update before they end, the field's protocol and the shipped default"


def build(name: str = "gym100k", steps: tuple[int, ...] = (100_000,), field: bool = False) -> Study:
    """A Gymnasium study's page; `field`: its cells ran the field's protocol (no update in the random phase)."""
    step = steps[-1]
    budget = f"{step // 1000}k"
    directory = os.path.join(RESULTS, name)
    cells = study_cells(name)
    protocol_name = "the field's protocol" if field else "the paper's Algorithm 1 protocol"
    title = f"Gymnasium MuJoCo v5 at {budget}, {protocol_name}: SSPG against SAC"
    early = " At 100k this tests the claim early in training only: the paper's curves run past 300k." * (
        step == 100_000
    )
    updates = FIELD_UPDATES if field else OLD_UPDATES
    protocol = _protocol(name, budget, early, updates)
    status = cells_status(cells)
    reading = study_reading(name, step, cells)
    if not any(os.path.exists(os.path.join(c.workdir, "cell.json")) for c in cells):
        body = "\n".join(["## Protocol\n", protocol, reading, status])
        return Study(name, title, f"{status}No cell has finished yet.\n", body)
    reference = load_reference(REFERENCE)
    groups, tables = campaign([directory], list(steps), reference, BASELINE, f"{name}.png")
    envs = sorted({e for e, _ in groups})
    pairs = study_pairs(name)
    rows = {p: [r for env in envs if (r := cmp.comparison(groups, env, *p, step))] for p in pairs}
    agents = {a for p in pairs for a in p}
    crossing = [
        _label(r, "crosses temperature rules")
        for p in CROSSING
        for env in envs
        if (r := cmp.comparison(groups, env, *p, step))
    ]
    temperature = [
        r for p in TEMPERATURE if set(p) <= agents for env in envs if (r := cmp.comparison(groups, env, *p, step))
    ]
    overall = {p: r for p in pairs if (r := _aggregate(groups, step, p))}
    runs = find_runs([directory])
    returns = last_training_returns(runs, step, agent_label)
    floors = {env: cmp.floor(groups, env) for env in envs}
    training = [
        r for arm, base in pairs for r in training_comparisons(runs, step, EVERY, agent_label, (arm,), base, floors)
    ]
    machines = machines_table([c.workdir for c in cells])
    finished = frozenset(key for key, seeds in groups.items() if len(at(seeds, step)))
    claim = claim_table(groups, step, rows, overall, finished, pairs)
    published = reference.training[0] if reference.training else None
    arms = ("sspg", "sspg-fixed", "sac", "sac-fixed")
    body = [
        "## Protocol\n",
        protocol,
        reading,
        status,
        *([f"The machines the finished cells ran on:\n\n{machines}"] if machines else []),
        costs_table(cells),
        "## Each task\n",
        tables,
        f"![Gymnasium curves]({name}.png)\n",
        "## The paper's claim, at one temperature rule\n",
        claim,
        cmp.floors_said(groups, envs),
        "Each task, each pair:\n",
        cmp.table(_outside([r for p in pairs for r in rows[p]])),
        _overall_section(overall),
        *(
            [
                "## Across temperature rules, and the temperature alone\n",
                "`sspg-fixed - sac` crosses temperature rules (alpha 0.2 against a learned alpha): a description, "
                "in no claim. The temperature alone on each algorithm, `sac-fixed - sac` and `sspg-fixed - sspg`:\n",
                cmp.table(_outside(crossing + temperature)),
            ]
            if crossing or temperature
            else []
        ),
        "## Our SAC against published SAC\n",
        "A claim against a weaker SAC than the field's says less; the SAC parity study "
        "([sac_parity](sac_parity.md)) measures a peer on this protocol.\n",
        against_references(results(groups, [step], BASELINE), BASELINE, reference.published),
        *(_field_sections(groups, step, name) if field else []),
        "## The paper's metric: the last training episode\n",
        f"Each seed's last training episode ending by {budget} (mean ± sample standard deviation over seeds, ddof 1, "
        "their number in brackets), beside the paper's Table 1 (Gym **v2**, at a budget it does not state, ± as "
        "the paper gives it: where ours stand, not who wins). Training acts on the policy's samples, evaluation "
        "on `tanh(mu)`, so the two can disagree.\n",
        training_table(returns, published, [a for a in arms if any(a in v for v in returns.values())]),
        "By the same rule, each pair:\n",
        cmp.table(_outside(training)),
        "## What the learners report\n",
        learners_table(learner_stats([directory], step), step),
    ]
    return Study(name, title, claim, "\n".join(body), f"{name}.png")


def _protocol(name: str, budget: str, early: str, updates: str) -> str:
    """The page's protocol, from `sweeps/<name>.py` itself: its tasks, arms, seeds and the claims its arms allow."""
    sweep = _sweep(name)
    agents, seeds, per = set(sweep.agents), tuple(sweep.seeds), sweep.seeds_per_cell
    outside = [e.split(":")[-1] for e in sweep.envs if e not in PAPER_TASKS]
    tasks = f"- Tasks: Gymnasium MuJoCo v5. The paper's Figure 1 (its claim): {PAPER_TASKS_SAID}."
    if outside == ["HalfCheetah-v5"]:
        tasks += "\n  HalfCheetah (its Table 1 only, no SAC row) is shown, outside the claim."
    elif outside:
        tasks += f"\n  Outside the claim: {', '.join(outside)}."
    fixed = {"sspg-fixed", "sac-fixed"} <= agents
    arms = "- Arms, no per-task tuning: " + LEARNED_ARMS + (";\n  " + FIXED_ARMS if fixed else "") + "."
    span = f"{seeds[0]}-{seeds[-1]}" if seeds == tuple(range(seeds[0], seeds[-1] + 1)) else ", ".join(map(str, seeds))
    grouped = "trained as one group a cell" if per >= len(seeds) else f"in cells of {per}, each trained as one group"
    precision = sweep.overrides.get("precision", "auto")
    seeds_said = f"- Seeds {span} {grouped}, {precision}, {budget} steps, 10k uniform random steps first ({updates});"
    pairs = [f"{label} (`{a} - {b}`)" for label, (a, b) in PAIRS.items() if {a, b} <= agents]
    claims = "Claims at one temperature rule: " + "\n  and ".join(pairs) + "."
    if all(set(p) <= agents for p in CROSSING):
        claims += "\n  `sspg-fixed - sac` crosses temperature rules: it is shown, labelled, and enters no claim."
    rest = REST.format(early=early, claims=claims, name=name)
    return "\n".join([tasks, arms, seeds_said]) + "\n" + rest


def _field_sections(groups, step: int, name: str) -> list[str]:
    """A field's-protocol study's own sections: its change from the old protocol's study, and SAC parity re-read."""
    from eval.plot import load_groups
    from eval.results.change import change_table, replication_table
    from eval.results.studies import sac_parity

    old = load_groups(find_runs([os.path.join(RESULTS, "gym100k")]))
    parity_groups = load_groups(find_runs([os.path.join(RESULTS, sac_parity.NAME)]))
    arm = "sac-no-warmup-updates"
    names = (f"`{arm}` (sac_parity)", f"`sac` ({name})", "`sac` (gym100k)")
    replicated = []
    for env in sac_parity.PEER_TASKS:
        said = replication_table(
            parity_groups.get((env, arm), []), groups.get((env, "sac"), []), old.get((env, "sac"), []), step, names
        )
        if said:
            replicated += [f"{env.split(':')[-1]}, at {step // 1000}k:\n", said]
    peers = [p for p in sac_parity._peer_cells() if os.path.exists(os.path.join(p, "cell.json"))]
    peer = load_groups(find_runs(peers)) if peers else {}
    both = {**groups, **peer}
    parity = [r for e in sac_parity.PEER_TASKS if (r := cmp.comparison(both, e, "sac", sac_parity.PEER, step))]
    return [
        "## The change from the paper's Algorithm 1 protocol (`gym100k`)\n",
        "The same arms and tasks under the protocol the earlier study ran (updates through the random phase, seeds "
        "0-4) and under this one (none before it ends, seeds 5-9).\n",
        change_table(old, groups, step, ("sspg", "sac"), "gym100k", name),
        "## SAC parity, re-read under the new default\n",
        f"Our `sac` as it now ships against Stable-Baselines3's SAC on our protocol (`{sac_parity.PEER}`, whose "
        "`learning_starts` this protocol now matches; [sac_parity](sac_parity.md)), SB3's mean the margin's "
        "baseline:\n",
        cmp.table(parity) or "No task has both yet.\n",
        "## The parity finding on seeds of its own\n",
        f"The SAC parity study's `{arm}` (seeds 0-4) ran this study's `sac` config: "
        "`tests/test_committed_cells.py` compares every resolved training field but the seeds, the workdir, the "
        "names and the thread count. This study's `sac` runs it on seeds 5-9. Each row is a description with its "
        "95% Welch interval: neither study declared this reading before its data, so no verdict is read from it; "
        "the two studies also differ in their code's commit.\n",
        *(replicated or ["No task has the three cells yet.\n"]),
    ]


def _label(row: cmp.Comparison, note: str) -> cmp.Comparison:
    import dataclasses

    return dataclasses.replace(row, note=note)


def _overall_section(overall: dict) -> str:
    """The aggregate's rows, or why there are none yet: an empty table under its heading would read as lost."""
    said = (
        "Over the paper's tasks (each task's difference as a share of the baseline's progress over the random policy, "
        "equal weights"
    )
    if not overall:
        return f"{said}): none yet, as it needs two of the paper's tasks with both arms' cells.\n"
    return f"{said}; margin {cmp.MARGIN}):\n\n" + cmp.table(list(overall.values()), digits=3)


def _aggregate(groups, step: int, pair: tuple[str, str]) -> cmp.Comparison | None:
    """`arm - baseline` over the paper's tasks both have at `step` and the aggregate can hold (a random policy's
    return, the baseline above it); its task column names them where they are fewer than the six."""
    import dataclasses

    arm, baseline = pair
    mine = [
        e
        for e in PAPER_TASKS
        if len(at(groups.get((e, arm), []), step)) and len(at(groups.get((e, baseline), []), step))
    ]
    mine = cmp.aggregable(groups, step, baseline, mine)
    if len(mine) < 2:
        return None  # One task is its own row, not an aggregate.
    found = cmp.aggregate_comparison(groups, step, arm, baseline, mine)
    if found is None:
        return None
    if len(mine) < len(PAPER_TASKS):
        found = dataclasses.replace(found, env=f"{found.env} ({', '.join(e.split(':')[-1] for e in mine)})")
    return found


def _outside(rows: list[cmp.Comparison]) -> list[cmp.Comparison]:
    """Rows with a task outside the paper's claim labelled as such."""
    import dataclasses

    return [r if r.env in PAPER_TASKS else dataclasses.replace(r, env=r.env + " (outside the claim)") for r in rows]


def _verdict_cell(row: cmp.Comparison | None, arm_finished: bool, baseline: str) -> str:
    """One task's cell in the claim table: its verdict, or why it has none."""
    if row is None:
        return f"no {baseline} cells yet" if arm_finished else "no cells"
    return _marked(row)


def _marked(row: cmp.Comparison) -> str:
    """A verdict as the claim table writes it: `(unsteady)` where an evaluation before the budget reads otherwise."""
    return row.verdict.said + ("" if row.steady else " (unsteady)")


def design(groups, step: int, baseline: str) -> list[tuple[float, float, float]] | None:
    """Each paper task's `(mean, sd, random return)` of `baseline` at `step`, for the claim's operating
    characteristics; None until every paper task has it."""
    out = []
    for env in PAPER_TASKS:
        b, low = at(groups.get((env, baseline), []), step), cmp.floor(groups, env)
        if len(b) < MIN_SEEDS or low is None:
            return None
        out.append((float(b.mean()), float(b.std(ddof=1)), low))
    return out


def study_pairs(name: str) -> list[tuple[str, str]]:
    """The pairs of `PAIRS` whose two arms are both in `sweeps/<name>.py`'s agents."""
    agents = set(_sweep(name).agents)
    return [p for p in PAIRS.values() if set(p) <= agents]


def _sweep(name: str):
    """`sweeps/<name>.py`'s sweep config."""
    from launch.sweeping.sweep_file import load_python_file

    return load_python_file(f"sweeps/{name}.py", "sweep file").get_config()


def claim_table(groups, step: int, rows: dict, overall: dict, finished: frozenset = frozenset(), pairs=None) -> str:
    """Per pair: each paper task's verdict, the claim over the six (its family), the aggregate, and what the design
    can show: the shares of simulated studies that read holds, fails and not shown if the arm were the baseline's
    equal, and if it were worse by the margin on every task.

    `finished` holds the `(task, arm)` pairs with seeds at the budget, so a task the arm has finished and the
    baseline has not reads as waiting on the baseline rather than as having no cells."""
    from eval.results.verdicts import operating

    names = [e.split(":")[-1] for e in PAPER_TASKS]
    lines = [
        "| pair | " + " | ".join(names) + " | the claim over the paper's 6 | over its tasks with cells |",
        "|---" * (len(names) + 3) + "|",
    ]
    notes = []
    for label, pair in PAIRS.items():
        if pairs is not None and pair not in pairs:
            continue
        arm, baseline = pair
        mine = {r.env: r for r in rows.get(pair, [])}
        if not mine:
            lines.append(f"| {arm} - {baseline} ({label}) | " + " | ".join("no cells" for _ in names) + " | - | - |")
            continue
        cells = [_verdict_cell(mine.get(e), (e, arm) in finished, baseline) for e in PAPER_TASKS]
        found = [mine[e] for e in PAPER_TASKS if e in mine]
        claimed = cmp.claim(found, len(PAPER_TASKS))
        agg = overall.get(pair)
        overall_word = f"{_marked(agg)} ({agg.verdict.shown(3)})" if agg else "-"
        lines.append(f"| {arm} - {baseline} ({label}) | " + " | ".join(cells) + f" | **{claimed}** | {overall_word} |")
        notes.append(f"- {arm} - {baseline}: the family is {cmp.family(found)}.")
        shape = design(groups, step, baseline)
        if shape is not None:
            oc = operating(shape)
            said = lambda case, oc=oc: ", ".join(f"{oc[case][c]:.0%} {c}" for c in ("holds", "fails", "not shown"))
            notes.append(
                f"  What this design can show (simulated at {baseline}'s own means and spreads, 5 seeds an arm): "
                f"an arm equal to {baseline} on every task reads {said('equal')}; one worse by the margin on every "
                f"task, {said('worse')}."
            )
    lines.append(
        "\nA task's verdict, and the aggregate's, is the rule's at the budget; `(unsteady)`: one of the two "
        "evaluations before it gives another (the tables below have their numbers). The claim **holds** where "
        "every one of the six tasks is ahead or comparable, **fails** where Holm's step-down names a task behind, "
        "and is **not shown** otherwise."
    )
    return "\n".join(lines) + "\n\n" + "\n".join(notes) + ("\n" if notes else "")
