"""Arms held against a baseline at a budget, by `verdicts`' rule, each verdict checked for steadiness.

A `Comparison` is one row of a verdict table: `arm - baseline` on one task (or over all tasks,
normalised) at one step, its `Verdict`, the verdicts at the `LOOKBACK` evaluations before the budget
(a verdict that differs there is one evaluation's: the page says so with those numbers), and for an
undecided one how many seeds a study of this spread would need to decide it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from eval.results.stats import MIN_SEEDS, aggregate_difference, at, mean_difference
from eval.results.verdicts import MARGIN, WORDS, Verdict, margin_of, seeds_to_decide

LOOKBACK = 2  # Evaluations before the budget each verdict is checked against.


@dataclasses.dataclass(frozen=True)
class Comparison:
    """One verdict row: `arm - baseline` on `env` at `step`."""

    env: str  # A task, or "all N tasks" for the aggregate.
    arm: str
    baseline: str
    step: int
    verdict: Verdict
    seeds: tuple[int, int]  # The arm's and the baseline's.
    before: tuple[tuple[int, Verdict], ...] = ()  # The `LOOKBACK` evaluations before `step` both reached.
    to_decide: int | None = None  # Seeds an arm to decide an undecided verdict; None past the largest count.
    precisions: tuple[str, str] = ("float32", "float32")
    estimated: bool = True  # Whether `to_decide` was estimated (not for the aggregate over tasks).
    note: str = ""  # Said after the verdict, e.g. that neither arm learns on the task.

    @property
    def steady(self) -> bool:
        return all(v.word == self.verdict.word for _, v in self.before)

    @property
    def task(self) -> str:
        return self.env.split(":")[-1]


def compare(a: np.ndarray, b: np.ndarray) -> Verdict | None:
    """`mean(a) - mean(b)` with its interval and the declared margin; None below `MIN_SEEDS` on either side."""
    if min(len(a), len(b)) < MIN_SEEDS:
        return None
    return Verdict(*mean_difference(a, b), margin_of(b.mean()))


def precision_of(groups, env: str, agent: str) -> str:
    """The precision an agent's runs on `env` trained in (`config.json`), e.g. "float32", or several joined by "+"."""
    return "+".join(sorted({s.get("precision", "float32") for s in groups.get((env, agent), [])})) or "-"


def steps_before(groups, env: str, agents: tuple[str, ...], step: int, lookback: int = LOOKBACK) -> list[int]:
    """The last `lookback` evaluation steps before `step` that some run of each of `agents` on `env` reached."""
    common = None
    for agent in agents:
        reached = {int(x) for s in groups.get((env, agent), []) for x in s["steps"] if x < step}
        common = reached if common is None else common & reached
    return sorted(common or ())[-lookback:]


def row(
    env: str, arm: str, baseline: str, step: int, a: np.ndarray, b: np.ndarray, before=(), precisions=None
) -> Comparison | None:
    """The comparison of returns `a` against `b` (one per seed); how many seeds would decide it, where undecided."""
    found = compare(a, b)
    if found is None:
        return None
    to_decide = seeds_to_decide(a, b) if found.word == "undecided" else None
    return Comparison(
        env, arm, baseline, step, found, (len(a), len(b)), tuple(before), to_decide, precisions or ("float32",) * 2
    )


def comparison(groups, env: str, arm: str, baseline: str, step: int) -> Comparison | None:
    """`arm - baseline` on `env` at `step` with its steadiness; None where either lacks `MIN_SEEDS` seeds there."""
    before = []
    for earlier in steps_before(groups, env, (arm, baseline), step):
        v = compare(at(groups[env, arm], earlier), at(groups[env, baseline], earlier))
        if v is not None:
            before.append((earlier, v))
    a, b = at(groups.get((env, arm), []), step), at(groups.get((env, baseline), []), step)
    precisions = (precision_of(groups, env, arm), precision_of(groups, env, baseline))
    return row(env, arm, baseline, step, a, b, before, precisions)


def aggregate_comparison(
    groups, step: int, arm: str, baseline: str, normalise: dict[str, float], envs: list[str]
) -> Comparison | None:
    """`arm - baseline` over `envs`: the mean over tasks of each task's difference divided by `normalise[env]`,
    seeds resampled within each task; its margin the mean over tasks of each task's own margin (`MARGIN` of the
    size of the baseline's mean there) divided by the same normaliser, which is `MARGIN` of the baseline's mean
    normalised score where its returns are positive, and stays each task's own where they are not (Reacher's).
    None where a task lacks either arm at `step`. Its steadiness is read at the evaluations before `step` all
    tasks reached."""
    if any(e not in normalise for e in envs):
        return None  # A task without a normaliser cannot be averaged in.

    def at_step(s: int) -> tuple[Verdict, tuple[int, int]] | None:
        pairs = [(at(groups.get((e, arm), []), s), at(groups.get((e, baseline), []), s)) for e in envs]
        if not envs or any(min(len(x), len(y)) < MIN_SEEDS for x, y in pairs):
            return None
        norms = [normalise[e] for e in envs]
        level = float(np.mean([abs(y.mean()) / n for (_, y), n in zip(pairs, norms)]))  # Mean task margin / MARGIN.
        seeds = (min(len(x) for x, _ in pairs), min(len(y) for _, y in pairs))
        return Verdict(*aggregate_difference(pairs, norms), MARGIN * level or 1e-12), seeds

    found = at_step(step)
    if found is None:
        return None
    common = set.intersection(*(set(steps_before(groups, e, (arm, baseline), step)) for e in envs))
    before = [(s, v) for s in sorted(common)[-LOOKBACK:] if (got := at_step(s)) for v in (got[0],)]
    return Comparison(f"all {len(envs)} tasks", arm, baseline, step, found[0], found[1], tuple(before), estimated=False)


def claim(rows: list[Comparison], tasks: int) -> str:
    """The paper's "comparably or outperforms" over `tasks` tasks from an arm's rows: `holds` where every task is
    ahead or comparable, `fails` where one is behind, `undecided` where one is undecided and none behind, and
    `not decided yet` while tasks lack a verdict."""
    words = [r.verdict.word for r in rows]
    if "behind" in words:
        return "fails"
    if len(rows) < tasks:
        return "not decided yet"
    return "undecided" if "undecided" in words else "holds"


def digits_for(rows: list[Comparison]) -> int:
    """Decimals that show a table's differences against its margins: 0 for returns in the tens and up."""
    smallest = min((r.verdict.margin for r in rows), default=10.0)
    return 0 if smallest >= 10 else 1 if smallest >= 1 else 3


def table(rows: list[Comparison], digits: int | None = None) -> str:
    """Rows as a markdown table, one verdict a row: the difference, margin and verdict, the evaluations before
    (`steady`, or each one's verdict and numbers where one differs), and the seeds that would decide it.
    Decimals are `digits`, or each row's own for its margin (`digits_for`)."""
    if not rows:
        return ""
    fixed = digits
    lines = [
        "| task | comparison | seeds | difference [95% CI] | margin | verdict | the evaluations before | "
        "seeds to decide |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        digits = digits_for([r]) if fixed is None else fixed
        across = f" ({r.precisions[0]} against {r.precisions[1]})" if r.precisions[0] != r.precisions[1] else ""
        before = "steady" if r.steady else "; ".join(f"{_k(s)} {v.word}, {v.shown(digits)}" for s, v in r.before)
        if not r.before:
            before = "-"
        decide = "-"
        if r.verdict.word == "undecided":
            decide = f"about {r.to_decide}" if r.to_decide else "more than 200" if r.estimated else "not estimated"
        word = f"**{r.verdict.word}**" + (f" ({r.note})" if r.note else "")
        lines.append(
            f"| {r.task} | {r.arm} - {r.baseline}{across} | {r.seeds[0]}, {r.seeds[1]} | {r.verdict.shown(digits)} | "
            f"{r.verdict.margin:.{digits}f} | {word} | {before} | {decide} |"
        )
    return "\n".join(lines) + "\n"


def counts(rows: list[Comparison]) -> str:
    """`2 ahead, 3 comparable, 1 undecided`: how many rows each word has, in `WORDS` order."""
    words = [r.verdict.word for r in rows]
    return ", ".join(f"{words.count(w)} {w}" for w in WORDS if w in words) or "none"


def _k(step: int) -> str:
    return f"{step // 1000}k" if step % 1000 == 0 else str(step)
