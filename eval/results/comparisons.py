"""Arms held against a baseline at a budget, by `verdicts`' rule, each verdict checked for steadiness.

A `Comparison` is one row of a verdict table: `arm - baseline` on one task (or over all tasks,
normalised) at one step, its `Verdict`, the verdicts at the `LOOKBACK` evaluations before the budget
(a verdict that differs there is one evaluation's: the page says so with those numbers), and for an
undecided one how many seeds a study of this spread would need to decide it (post hoc, with its range).

A task's margin is measured from the uniform-random policy's return there (`floor`: the mean of the
random-phase training episodes on the task, `eval.plot.load_groups`' "random", each seed's once: arms of one
protocol share a seed's uniform-random actions, so their random phases are the same episodes).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from eval.results import verdicts
from eval.results.stats import MIN_SEEDS, aggregate, at, t_quantile, welch
from eval.results.verdicts import MARGIN, WORDS, Verdict, magnitude, margin_of, seeds_to_decide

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
    to_decide: tuple | None = None  # Post hoc: (seeds, 10th, 90th percentile over resampled inputs); None: past 200.
    precisions: tuple[str, str] = ("float32", "float32")
    estimated: bool = True  # Whether `to_decide` was estimated (not for the aggregate over tasks).
    note: str = ""  # Said after the verdict, e.g. that neither arm learns on the task.

    @property
    def steady(self) -> bool:
        return all(v.word == self.verdict.word for _, v in self.before)

    @property
    def task(self) -> str:
        return self.env.split(":")[-1]


def random_episodes(groups, env: str) -> np.ndarray | None:
    """The distinct random-phase episode returns on `env`, or None where no run has one.

    A seed's series is taken once however many arms ran it: arms that share a seed and the protocol act the
    same uniform-random actions, so pooling each arm's copy would count the same episodes again and shrink
    the standard error with every arm added. Series that differ (another protocol, another library) all count.
    """
    kept: dict[tuple, np.ndarray] = {}
    for (e, _), seeds in groups.items():
        if e != env:
            continue
        for s in seeds:
            x = np.asarray(s.get("random", ()), dtype=float)
            if len(x):
                kept.setdefault((s["seed"], x.tobytes()), x)
    return np.concatenate(list(kept.values())) if kept else None


def floor(groups, env: str) -> float | None:
    """The uniform-random policy's mean return on `env` (`random_episodes`); None where no run has one (its
    margin is then measured from zero)."""
    episodes = random_episodes(groups, env)
    return None if episodes is None else float(episodes.mean())


def floors_said(groups, envs: list[str]) -> str:
    """Each task's random-policy return with its standard error and episode count: the margins' origin, data
    whose variation is stated rather than resampled (a margin is a tenth of the progress over it, so the
    floor's standard error moves a margin by a tenth of itself)."""
    said = []
    for env in envs:
        x = random_episodes(groups, env)
        if x is None:
            said.append(f"{env.split(':')[-1]} none (no random-phase episodes: margins from zero)")
            continue
        se = x.std(ddof=1) / np.sqrt(len(x)) if len(x) > 1 else 0.0
        said.append(f"{env.split(':')[-1]} {x.mean():.4g} (se {se:.2g}, {len(x)} episodes)")
    return "The uniform-random policy's return, each margin's origin: " + "; ".join(said) + ".\n"


def _interval(d: float, se: float, df: float, margin: float) -> Verdict:
    half = t_quantile(df) * se if se > 0 else 0.0
    return Verdict(d, d - half, d + half, margin, se, df)


def compare(a: np.ndarray, b: np.ndarray, floor: float | None = None) -> Verdict | None:
    """`mean(a) - mean(b)` with its Welch interval and the margin (`MARGIN` of `b`'s progress over `floor`, the
    random policy's return); None below `MIN_SEEDS` on either side."""
    if min(len(a), len(b)) < MIN_SEEDS:
        return None
    return _interval(*welch(a, b), margin_of(b.mean(), floor or 0.0))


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
    env: str,
    arm: str,
    baseline: str,
    step: int,
    a: np.ndarray,
    b: np.ndarray,
    before=(),
    precisions=None,
    floor: float | None = None,
) -> Comparison | None:
    """The comparison of returns `a` against `b` (one per seed); how many seeds would decide it, where undecided."""
    found = compare(a, b, floor)
    if found is None:
        return None
    to_decide = seeds_to_decide(a, b, floor or 0.0) if found.word == "undecided" else None
    return Comparison(
        env, arm, baseline, step, found, (len(a), len(b)), tuple(before), to_decide, precisions or ("float32",) * 2
    )


def comparison(groups, env: str, arm: str, baseline: str, step: int) -> Comparison | None:
    """`arm - baseline` on `env` at `step` with its steadiness; None where either lacks `MIN_SEEDS` seeds there."""
    before = []
    low = floor(groups, env)
    for earlier in steps_before(groups, env, (arm, baseline), step):
        v = compare(at(groups[env, arm], earlier), at(groups[env, baseline], earlier), low)
        if v is not None:
            before.append((earlier, v))
    a, b = at(groups.get((env, arm), []), step), at(groups.get((env, baseline), []), step)
    precisions = (precision_of(groups, env, arm), precision_of(groups, env, baseline))
    return row(env, arm, baseline, step, a, b, before, precisions, low)


def aggregate_comparison(groups, step: int, arm: str, baseline: str, envs: list[str]) -> Comparison | None:
    """`arm - baseline` over `envs`: the mean over tasks of each task's difference as a share of the baseline's
    progress over the random policy there (`stats.aggregate`: equal weights on one scale, the baseline's spread
    carried), its margin `MARGIN`. None where a task lacks either arm at `step`, a random policy's return, or a
    baseline above it (`aggregable` says which). Its steadiness is read at the evaluations before `step` all
    tasks reached."""
    if not envs or aggregable(groups, step, baseline, envs) != list(envs):
        return None
    floors = [floor(groups, e) for e in envs]

    def at_step(s: int) -> tuple[Verdict, tuple[int, int]] | None:
        pairs = [(at(groups.get((e, arm), []), s), at(groups.get((e, baseline), []), s)) for e in envs]
        if any(min(len(x), len(y)) < MIN_SEEDS for x, y in pairs):
            return None
        if any(not y.mean() > f for (_, y), f in zip(pairs, floors)):
            return None
        seeds = (min(len(x) for x, _ in pairs), min(len(y) for _, y in pairs))
        return _interval(*aggregate(pairs, floors), MARGIN), seeds

    found = at_step(step)
    if found is None:
        return None
    common = set.intersection(*(set(steps_before(groups, e, (arm, baseline), step)) for e in envs))
    before = [(s, v) for s in sorted(common)[-LOOKBACK:] if (got := at_step(s)) for v in (got[0],)]
    return Comparison(f"all {len(envs)} tasks", arm, baseline, step, found[0], found[1], tuple(before), estimated=False)


def aggregable(groups, step: int, baseline: str, envs: list[str]) -> list[str]:
    """The tasks of `envs` an aggregate can hold at `step`: a random policy's return, and the baseline above it."""
    kept = []
    for env in envs:
        low, b = floor(groups, env), at(groups.get((env, baseline), []), step)
        if low is not None and len(b) and b.mean() > low:
            kept.append(env)
    return kept


def claim(rows: list[Comparison], tasks: int) -> str:
    """The claim "comparable or better on every one of `tasks` tasks" from an arm's rows: `holds`, `fails` (Holm
    over the rows' tests of "behind") or `not shown` (`verdicts.claim`)."""
    return verdicts.claim([r.verdict for r in rows], tasks)


def family(rows: list[Comparison]) -> str:
    """The claim's family in words: how many tests it combines, how each side is controlled, which Holm rejects."""
    rejected = [r.task for r, out in zip(rows, verdicts.holm_behind([r.verdict for r in rows])) if out]
    said = f"{len(rows)} one-sided tests; holds: every one non-inferior at 2.5% (intersection-union); fails: Holm"
    return said + (f" rejects 'no worse than the margin' on {', '.join(rejected)}" if rejected else " rejects none")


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
        "seeds to decide (post hoc) |",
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
            decide = to_decide_said(r.to_decide) if r.estimated else "not estimated"
        word = f"**{r.verdict.word}**" + (" (worse, within the margin)" if r.verdict.within else "")
        word += f" ({r.note})" if r.note else ""
        lines.append(
            f"| {r.task} | {r.arm} - {r.baseline}{across} | {r.seeds[0]}, {r.seeds[1]} | {r.verdict.shown(digits)} | "
            f"{r.verdict.margin:.{digits}f} | {word} | {before} | {decide} |"
        )
    return "\n".join(lines) + "\n"


def to_decide_said(found: tuple | None) -> str:
    """`tens (post hoc 12; 8 to 60 over resampled inputs)`: the order of magnitude first, then its numbers."""
    if found is None:
        return "not estimated"
    point, low, high = found
    shown = lambda n: str(n) if n is not None else "over 200"
    return f"{magnitude(point)} (post hoc {shown(point)}; {shown(low)} to {shown(high)} over resampled inputs)"


def counts(rows: list[Comparison]) -> str:
    """`2 ahead, 3 comparable, 1 undecided`: how many rows each word has, in `WORDS` order."""
    words = [r.verdict.word for r in rows]
    return ", ".join(f"{words.count(w)} {w}" for w in WORDS if w in words) or "none"


def _k(step: int) -> str:
    return f"{step // 1000}k" if step % 1000 == 0 else str(step)
