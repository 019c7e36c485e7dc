"""The 2x2 temperature study's reading (RESULTS.md, DMC-100k): SSPG and SAC, each with a learned and a fixed alpha.

Three questions, task by task and in aggregate, each answered by a difference of mean returns at one
step budget with its 95% bootstrap interval (seeds resampled within each arm, `eval.table.mean_difference`):
  (a) learned temperatures: `sspg - sac`;
  (b) the same fixed temperature: `sspg-fixed - sac-fixed`;
  (c) how much of round 2's gap (`sac - sspg-fixed`, SSPG with the authors' fixed alpha against SAC as
      shipped) the learned temperature closes: `sspg - sspg-fixed`, and its share of that gap.
A question whose arms are not all there yet (cells in progress) is left out and named. A difference
between two arms that both score under `NEITHER` of the most an episode scores is marked: neither
learns there, so its sign says nothing about the algorithms. Where round 2 had a gap, the reading
says whose it was: the fixed temperature's where SAC at the same alpha falls behind SAC too and
(b) is not behind, SSPG's own where (b) is behind.

Where cells of different precisions meet in a difference, the precision control answers what the
precision alone does: `sac-float32 - sac`, the same agent and protocol in float32 and bfloat16
(`precision_control`); an interval that excludes zero makes every cross-precision difference confounded.
"""

from __future__ import annotations

import numpy as np

from eval.table import (
    MIN_SEEDS,
    VERDICTS,
    _at,
    against,
    aggregate_difference,
    mean_difference,
    precision_of,
    verdict,
)

LEARNED, FIXED = ("sspg", "sac"), ("sspg-fixed", "sac-fixed")  # (SSPG arm, SAC arm) with each temperature.
CONTROL = ("sac-float32", "sac")  # The precision control: sac in float32 against sac as the study ran it.
NEITHER = 0.05  # Both arms' means under this share of `norm`: neither learns on that task.
QUESTIONS = (
    ("(a) learned alpha: sspg - sac", LEARNED),
    ("(b) fixed alpha 0.2: sspg-fixed - sac-fixed", FIXED),
)


def _scores(groups, step: int) -> dict[str, dict[str, np.ndarray]]:
    """`{env: {arm: returns at step, one per seed}}` for the study's four arms."""
    out: dict[str, dict[str, np.ndarray]] = {}
    for (env, arm), seeds in groups.items():
        if arm in (*LEARNED, *FIXED) and len(values := _at(seeds, step)):
            out.setdefault(env, {})[arm] = values
    return out


def _diff(d: tuple[float, float, float], digits: int = 1) -> str:
    return f"{d[0]:+.{digits}f} [{d[1]:+.{digits}f}, {d[2]:+.{digits}f}]: {verdict(d[1], d[2])}"


def study(groups, step: int, norm: float = 1000.0) -> str:
    """The study's table and reading at `step`, in markdown; `norm` divides returns in the aggregate row."""
    scores = _scores(groups, step)
    envs = sorted(scores)
    header = (
        "| task | (a) sspg - sac | (b) sspg-fixed - sac-fixed | round 2's gap: sac - sspg-fixed | "
        "(c) closed by the learned alpha: sspg - sspg-fixed | share of the gap |"
    )
    lines = [header, "|---|---|---|---|---|---|"]
    verdicts: dict[str, dict[str, list[str]]] = {q: {} for q, _ in QUESTIONS}
    shares, pending = [], set()
    whose: dict[str, list[str]] = {}  # Whose round 2's gap was: {"temperature" | "sspg" | "unclear": tasks}.
    crossed = False
    for env in envs:
        arms, row, diffs = scores[env], [env], {}
        for question, (sspg, sac) in QUESTIONS:
            if sspg in arms and sac in arms:
                d = diffs[(sspg, sac)] = mean_difference(arms[sspg], arms[sac])
                across = _across(groups, env, sspg, sac)
                crossed |= bool(across)
                neither = _neither(arms[sspg], arms[sac], norm)
                notes = ", ".join(n for n in (across[2:], neither) if n)
                row.append(_diff(d) + (f" ({notes})" if notes else ""))
                clause = f"{env.split(':')[-1]} ({d[0]:+.0f}{across}{f', {neither}' if neither else ''})"
                verdicts[question].setdefault(verdict(d[1], d[2]), []).append(clause)
            else:
                row.append("-")
                pending.update(a for a in (sspg, sac) if a not in arms)
        gap = mean_difference(arms["sac"], arms["sspg-fixed"]) if "sac" in arms and "sspg-fixed" in arms else None
        row.append(_diff(gap) if gap else "-")
        if gap and "sspg" in arms:
            closed = mean_difference(arms["sspg"], arms["sspg-fixed"])
            share = "-"
            if gap[1] > 0:  # A gap there was (sspg-fixed behind sac by its interval): what share of it closed.
                share = f"{closed[0] / gap[0]:.0%}"
                shares.append(f"{env.split(':')[-1]} {share}")
            row += [_diff(closed), share]
        else:
            row += ["-", "-"]
        if gap and verdict(gap[1], gap[2]) == "ahead" and FIXED in diffs:
            kind, clause = _whose_task(groups, env, arms, diffs[FIXED], norm)
            whose.setdefault(kind, []).append(clause)
        pending.update(a for a in ("sac", "sspg-fixed", "sspg") if a not in arms)
        lines.append("| " + " | ".join(row) + " |")
    lines.append(_aggregate_row(scores, envs, norm))
    lines.append("")
    lines.append(_reading(verdicts, shares, scores, envs, norm, step))
    if whose:
        lines.append("\n" + _whose_gap(whose))
    if crossed:
        lines.append(
            "\nA difference marked with two precisions (`bfloat16 against float32`) compares cells that trained in "
            "different precisions. " + precision_control(groups, step)
        )
    if pending:
        lines.append(f"\nArms not yet at {step} steps on every task: {', '.join(sorted(pending))}.")
    return "\n".join(lines) + "\n"


def precision_control(groups, step: int) -> str:
    """The control's verdict at `step`: `sac-float32 - sac` per task where both ran, or that it has not yet run."""
    sentences = []
    for env in sorted({env for env, arm in groups if arm == CONTROL[0]}):
        a, b = (_at(groups.get((env, arm), []), step) for arm in CONTROL)
        if len(a) < MIN_SEEDS or len(b) < MIN_SEEDS:
            continue
        d = mean_difference(a, b)
        precisions = f"{precision_of(groups, env, CONTROL[0])} against {precision_of(groups, env, CONTROL[1])}"
        task = env.split(":")[-1]
        said = f"The precision control on {task}, `{CONTROL[0]} - {CONTROL[1]}` ({precisions}), is {_diff(d)}: "
        if verdict(d[1], d[2]) == "cannot tell apart":
            said += (
                "no effect of the precision alone is seen, so the cross-precision differences are read as they "
                f"stand, within that interval's width ({d[2] - d[1]:.0f})."
            )
        else:
            said += (
                "**the precision alone moves a result, so every cross-precision difference here is confounded** "
                "and answers nothing until both of its arms run in one precision."
            )
        sentences.append(said)
    if not sentences:
        return (
            f"The precision control (`{CONTROL[0]}` on cartpole-swingup, against the bfloat16 `{CONTROL[1]}`) "
            f"is not at {step} steps yet: read these as possibly confounded."
        )
    return " ".join(sentences)


def _neither(a: np.ndarray, b: np.ndarray, norm: float) -> str:
    """`"neither learns: both under <bar>"` where both arms' means are under `NEITHER` of `norm`, else ""."""
    bar = NEITHER * norm
    return f"neither learns: both under {bar:g}" if a.mean() < bar and b.mean() < bar else ""


def _whose_task(groups, env: str, arms, b: tuple[float, float, float], norm: float) -> tuple[str, str]:
    """Whose round 2's gap on `env` (which had one) was, from (b) and `sac - sac-fixed`: `(kind, clause)`."""
    task = env.split(":")[-1]
    if verdict(b[1], b[2]) == "behind":
        return "sspg", f"{task} ((b) {b[0]:+.0f}{_across(groups, env, *FIXED)})"
    fixed_sac = mean_difference(arms["sac"], arms["sac-fixed"])
    if verdict(fixed_sac[1], fixed_sac[2]) != "ahead":
        return "unclear", task
    neither = "; neither fixed-alpha arm learns" if _neither(*(arms[a] for a in FIXED), norm) else ""
    across = _across(groups, env, "sac", "sac-fixed")
    return "temperature", f"{task} (sac - sac-fixed {fixed_sac[0]:+.0f}{across}{neither})"


def _whose_gap(whose: dict[str, list[str]]) -> str:
    """The sentence of `_whose_task`'s answers: the fixed temperature's gap, SSPG's own, or not said."""
    parts = []
    if "temperature" in whose:
        parts.append(
            f"on {', '.join(whose['temperature'])}, SAC with the same fixed alpha falls behind SAC as shipped too and "
            "(b) is not behind: there the gap is the fixed temperature's, not SSPG's"
        )
    if "sspg" in whose:
        parts.append(
            f"on {', '.join(whose['sspg'])}, SSPG is behind SAC at the same fixed alpha: there the gap is SSPG's own"
        )
    if "unclear" in whose:
        parts.append(f"on {', '.join(whose['unclear'])}, these intervals do not say")
    where = "every task" if set(whose) == {"temperature"} else "the tasks"
    return f"Whose round 2's gap was, on {where} where SSPG with alpha fixed at 0.2 was behind sac: {'; '.join(parts)}."


def _across(groups, env: str, a: str, b: str) -> str:
    """`", <a's precision> against <b's>"` where the two arms trained in different precisions on `env`, else ""."""
    ours, theirs = precision_of(groups, env, a), precision_of(groups, env, b)
    return f", {ours} against {theirs}" if ours != theirs else ""


def _pairs(scores, envs, a: str, b: str):
    return [(scores[e][a], scores[e][b]) for e in envs if a in scores[e] and b in scores[e]]


def _aggregate_row(scores, envs, norm: float) -> str:
    row = [f"all {len(envs)} tasks, returns / {norm:g}"]
    for a, b in (LEARNED, FIXED, ("sac", "sspg-fixed"), ("sspg", "sspg-fixed")):
        pairs = _pairs(scores, envs, a, b)
        row.append(_diff(aggregate_difference(pairs, norm), 3) if len(pairs) == len(envs) and envs else "-")
    return "| " + " | ".join(row) + " | - |"


def _reading(verdicts, shares, scores, envs, norm: float, step: int) -> str:
    sentences = []
    for question, (sspg, sac) in QUESTIONS:
        by = verdicts[question]
        if not by:
            continue
        parts = [f"{against(k, sac)} on {', '.join(by[k])}" for k in VERDICTS if k in by]
        pairs = _pairs(scores, envs, sspg, sac)
        overall = ""
        if len(pairs) == len(envs):
            d = aggregate_difference(pairs, norm)
            overall = (
                f"; over all {len(envs)} tasks, {against(verdict(d[1], d[2]), sac)} ({d[0]:+.3f}, returns / {norm:g})"
            )
        sentences.append(f"With {question.split(':')[0][4:]}, {sspg} is {'; '.join(parts)}{overall}.")
    if shares:
        sentences.append(
            "Of round 2's gap to SAC (where SSPG with alpha fixed at 0.2 was behind sac), the learned temperature "
            f"closes {', '.join(shares)}."
        )
    if not sentences:
        return f"No question of the study can be answered yet at {step} steps."
    return f"At {step} steps, by the 95% interval of each difference of means: " + " ".join(sentences)
