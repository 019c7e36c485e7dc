"""Is our SAC a good SAC? A peer on our protocol, and each difference from the field's SAC alone.

Cells: `sweeps/sac_parity.py` (three one-change arms on Hopper-v5, `sac` on Hopper-v4, the arms ahead on
Hopper-v5 again on Walker2d-v5) and
`benchmarks/sb3_sac_cells.py` (Stable-Baselines3's SAC, `sb3-sac`, on Hopper-v5 and Walker2d-v5), all in
`benchmarks/results/sac_parity/`; `sac` on v5 is gym100k's committed cell (the same protocol). Questions:
ours against SB3's per task (parity by the margin rule, SB3's mean the baseline); each arm against `sac`
on Hopper-v5, and on Walker2d-v5 where it was ahead on Hopper; an arm ahead on both against SB3 (a question
asked after that finding, so labelled); `sac` on Hopper-v4 against SimbaV2's v4 figure. No default changes
on this evidence alone.
"""

from __future__ import annotations

import os

import numpy as np

from eval.plot import find_runs, load_groups
from eval.results import comparisons as cmp
from eval.results.figures import figure
from eval.results.page import PAGES, RESULTS, Study, cells_status, costs_table, machines_table, study_cells
from eval.results.published import spread_of, where
from eval.results.reading import study_reading
from eval.results.reference import load_reference
from eval.results.stats import at, mean_difference
from eval.results.tables import tables

NAME = "sac_parity"
STEP = 100_000
PEER = "sb3-sac"
PEER_TASKS = ("gym:Hopper-v5", "gym:Walker2d-v5")
ARMS = {  # arm -> the one difference from `sac` it tests
    "sac-no-warmup-updates": "no update before 10k steps (SB3, jaxrl; CleanRL before 5k)",
    "sac-half-entropy": "target entropy -|A|/2 (jaxrl)",
    "sac-torch-init": "PyTorch's nn.Linear initialisation (SB3, CleanRL)",
}
V4, V5, WALKER = "gym:Hopper-v4", "gym:Hopper-v5", "gym:Walker2d-v5"
REFERENCE = "eval/results/references/gym.json"
POST_HOC = (
    "Asked after the arm was found ahead of `sac` on both tasks, so not declared before the data: does the changed\n"
    "SAC reach SB3's? The same margin rule (10% of SB3's mean); `arm - sb3-sac`.\n"
)

PROTOCOL = """\
- Every cell is gym100k's protocol unchanged: 5 seeds, 100k steps, float32, 10k uniform random steps first,
  10 deterministic evaluation episodes every 10k on a separately seeded environment.
- `sb3-sac`: Stable-Baselines3 2.9.2's SAC with its own defaults and `learning_starts=10000` (so no update
  during the random steps), one seed a process, one thread, evaluated on our own evaluation environments
  (`benchmarks/sb3_sac_cells.py`).
- The arms, each one change from `sac` as shipped: {arms}.
- `sac` on Hopper-v4 sets our SAC beside SimbaV2's v4 figure without the version in between.
- An arm ahead of `sac` on Hopper-v5 by its interval runs on Walker2d-v5 too (`CONFIRM` in the sweep file)
  before this page calls it a cause of the gap.
- Verdicts: the margin rule (10% of the baseline's mean); see [verdicts](verdicts.md). No default changes
  here: the claim tables rest on the shipped protocol.
- Run: `python launch/sweep.py --sweep=sweeps/sac_parity.py --dir=benchmarks/results/sac_parity` and
  `python benchmarks/sb3_sac_cells.py --env=gym:Hopper-v5 --dir=benchmarks/results/sac_parity` (and Walker2d-v5).
"""


def _groups():
    """Our `sac` on the peer's tasks from gym100k (its other arms are that study's), and every cell of this study."""
    gym = load_groups(find_runs([os.path.join(RESULTS, "gym100k")]))
    mine = load_groups(find_runs([os.path.join(RESULTS, NAME)])) if os.path.isdir(os.path.join(RESULTS, NAME)) else {}
    wanted = {*PEER_TASKS, V4}
    return {**{(e, a): s for (e, a), s in gym.items() if e in wanted and a == "sac"}, **mine}


def _peer_cells() -> list[str]:
    return [os.path.join(RESULTS, NAME, e.replace(":", "_"), PEER, "seeds0-4") for e in PEER_TASKS]


def build() -> Study:
    cells = study_cells(NAME)
    status = cells_status(cells).rstrip("\n")
    peers = [p for p in _peer_cells() if os.path.exists(os.path.join(p, "cell.json"))]
    status += f" The peer's cells: {len(peers)} of {len(PEER_TASKS)} finished.\n"
    title = "Is our SAC a good SAC? A peer on our protocol, each difference alone"
    arms = "; ".join(f"`{a}`: {why}" for a, why in ARMS.items())
    protocol = PROTOCOL.format(arms=arms)
    groups = _groups()
    reference = load_reference(REFERENCE)
    parity = [r for e in PEER_TASKS if (r := cmp.comparison(groups, e, "sac", PEER, STEP))]
    effects = [r for a in ARMS if (r := cmp.comparison(groups, V5, a, "sac", STEP))]
    confirmed = {r.arm: r for a in ARMS if (r := cmp.comparison(groups, WALKER, a, "sac", STEP))}
    both = [
        r.arm
        for r in effects
        if r.verdict.word == "ahead" and r.arm in confirmed and confirmed[r.arm].verdict.word == "ahead"
    ]
    changed = [r for a in both for e in PEER_TASKS if (r := cmp.comparison(groups, e, a, PEER, STEP))]
    v4 = at(groups.get((V4, "sac"), []), STEP)
    simba = next((p for p in reference.published if p.step == STEP and V5 in p.scores and "v4" in p.agent), None)
    os.makedirs(PAGES, exist_ok=True)
    figure(groups, os.path.join(PAGES, f"{NAME}.png"), None, STEP)
    machines = machines_table([c.workdir for c in cells] + _peer_cells())
    v4_said = _v4_line(v4, simba, at(groups.get((V5, "sac"), []), STEP))
    words = _words(parity, effects, confirmed, simba, groups, changed, v4_said if len(v4) and simba else "")
    body = [
        "## Protocol\n",
        protocol,
        study_reading(NAME, STEP, cells),
        status,
        *([f"The machines the finished cells ran on:\n\n{machines}"] if machines else []),
        costs_table(cells),
        "## What it finds\n",
        words,
        "## Ours against Stable-Baselines3's SAC\n",
        "`sac - sb3-sac`, SB3's mean the baseline of the margin:\n",
        cmp.table(parity) or "No task has both yet.\n",
        "## Each difference alone, on Hopper-v5 (and on Walker2d-v5 where Hopper found one ahead)\n",
        cmp.table(effects + list(confirmed.values())) or "No arm has reached 100k yet.\n",
        *(
            ["## The arm ahead on both tasks against Stable-Baselines3's SAC\n", POST_HOC, cmp.table(changed)]
            if changed
            else []
        ),
        "## Hopper-v4 against SimbaV2's v4 figure\n",
        _sentence(v4_said),
        "## Each task\n",
        _task_tables(groups),
        f"![SAC parity curves]({NAME}.png)\n",
    ]
    return Study(NAME, title, words, "\n".join(body), f"{NAME}.png")


def _v4_line(v4: np.ndarray, simba, v5: np.ndarray | None = None) -> str:
    """`sac` on Hopper-v4 against SimbaV2's v4 figure (two-sample, from its 10 seeds' spread), and against our `sac`
    on Hopper-v5."""
    if not len(v4):
        return "The Hopper-v4 cell has not reached 100k yet.\n"
    ours = f"our `sac` on Hopper-v4 at 100k: {v4.mean():.0f} over {len(v4)} seeds"
    if simba is None:
        return ours + ".\n"
    figure_, spread = simba.scores[V5]
    place = where(v4, figure_, False, *spread_of(simba, V5))
    shown = f"{figure_:.0f} ± {spread:.0f} ({simba.seeds} seeds, {simba.spread})" if spread else f"{figure_:.0f}"
    said = f"{ours}; SimbaV2's v4 SAC {shown}; {place}"
    said += {
        "ours below it": ", on v4 too, so the version between v4 and v5 does not close the gap",
        "ours above it": ", on v4",
    }.get(place.split(":")[0], ", so on v4 the gap is not shown")
    if v5 is not None and len(v5):
        d, lo, hi = mean_difference(v4, v5)
        said += f"; our `sac` on v4 minus on v5 {d:+.0f} [{lo:+.0f}, {hi:+.0f}]"
        said += " (two environments: a description, not a verdict)"
    return said + ".\n"


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:]


def _task_tables(groups) -> str:
    """Each task's table; the aggregate over the v5 tasks only: Hopper-v4 is a version check `sac` alone ran."""
    v4 = {k: v for k, v in groups.items() if k[0] == V4}
    rest = {k: v for k, v in groups.items() if k[0] != V4}
    return "".join(tables(g, [STEP]) for g in (v4, rest) if g).replace("### ", "#### ")


def _unsteady(r) -> str:
    """` (not steady: 80k undecided; 90k behind)` where an earlier evaluation's verdict differs, else ""."""
    return "" if r.steady else " (not steady: " + "; ".join(f"{s // 1000}k {v.word}" for s, v in r.before) + ")"


def _second_task(hopper, walker, simba, groups) -> str:
    """What Walker2d-v5 says of an arm ahead on Hopper-v5, and where its means stand against SimbaV2's figures."""
    if walker is None:
        return "its Walker2d-v5 cell has not reached 100k yet; until it does, one task's finding, not a cause."
    both = walker.verdict.word == "ahead"
    said = f"on Walker2d-v5 **{walker.verdict.word}**, {walker.verdict.shown()}"
    said += _unsteady(walker)
    if simba:
        against = []
        for env in (V5, WALKER):
            values = at(groups.get((env, hopper.arm), []), STEP)
            if env in simba.scores and len(values):
                figure_ = simba.scores[env][0]
                place = where(values, figure_, False, *spread_of(simba, env))
                against.append(f"{env.split(':')[-1]} {values.mean():.0f} against {figure_:.0f} ({place})")
        said += "; its means against SimbaV2's v4 SAC: " + ", ".join(against)
    if both:
        return (
            said + ". Ahead on both tasks: this difference explains at least part of the gap; a change of default is "
            "a separate decision (none changes here)."
        )
    return said + ". Not ahead on both tasks: not shown to be a cause of the gap."


def _against_peer(rows) -> str:
    """One bullet: whether an arm ahead of `sac` on both tasks reaches SB3's SAC, from its `arm - sb3-sac` rows."""
    words = {r.verdict.word for r in rows}
    each = "; ".join(f"{r.task} **{r.verdict.word}**, {r.verdict.shown()}" for r in rows)
    if words <= {"comparable", "ahead"} and len(rows) == len(PEER_TASKS):
        found = "it reaches SB3's SAC by the margin on both tasks"
    elif "behind" in words:
        found = "it still falls short of SB3's SAC"
    else:
        found = "whether it reaches SB3's SAC, five seeds cannot decide"
    return f"- `{rows[0].arm}` against `sb3-sac` (asked after it was ahead on both): {each}; {found}."


def _words(parity, effects, confirmed, simba, groups, changed=(), v4_said="") -> str:
    """The verdict in words, one bullet a finding, each from its rows."""
    bullets = []
    for r in parity:
        if r.verdict.word == "comparable":
            said = "parity with SB3 by the margin (comparable)"
        elif r.verdict.word == "ahead":
            said = f"ours ahead of SB3 by {r.verdict.difference:.0f}"
        elif r.verdict.word == "behind":
            said = f"ours falls short of SB3 by {-r.verdict.difference:.0f} ({r.verdict.shown()})"
        else:
            said = f"the data cannot decide parity with SB3 (seeds to decide: {cmp.to_decide_said(r.to_decide)})"
        bullets.append(f"- {r.task}: {said}; `sac - sb3-sac` {r.verdict.shown()}, margin {r.verdict.margin:.0f}.")
    missing = [t for t in PEER_TASKS if t not in {r.env for r in parity}]
    if missing:
        bullets.append(f"- Parity with SB3 not yet measured on {', '.join(t.split(':')[-1] for t in missing)}.")
    ahead = [r for r in effects if r.verdict.word == "ahead"]
    for r in effects:
        said = f"**{r.verdict.word}**, {r.verdict.shown()}{_unsteady(r)}"
        bullets.append(f"- `{r.arm}` against `sac` on Hopper-v5: {said}.")
    for r in ahead:
        bullets.append(f"- `{r.arm}` (ahead on Hopper-v5): {_second_task(r, confirmed.get(r.arm), simba, groups)}")
    if len(effects) < len(ARMS):
        bullets.append(f"- {len(ARMS) - len(effects)} of the {len(ARMS)} one-change arms have not reached 100k yet.")
    elif not ahead:
        bullets.append(
            "- No single change is ahead of `sac` by its interval: none is shown, alone, to explain the gap (an "
            "undecided difference is not shown to be zero either); the field's-protocol study re-runs the first "
            "on other seeds."
        )
    for arm in dict.fromkeys(r.arm for r in changed):
        bullets.append(_against_peer([r for r in changed if r.arm == arm]))
    if v4_said:
        bullets.append(f"- {_sentence(v4_said.strip())}")
    return "\n".join(bullets) + "\n"
