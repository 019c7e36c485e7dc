"""A sweep's results: curves with 95% bands, and tables of mean and IQM with stratified-bootstrap intervals.

    python eval/table.py SWEEP_DIR [SWEEP_DIR ...] [--steps 100000] [--reference ref.json] \
        [--baseline sac] [--out results]

Reads every run under the folders (`config.json` and `metrics/eval.csv`, as
`eval/plot.py`), grouped by env and agent. For each env and step budget (default:
the last evaluation step its runs reach), per agent: the number of seeds, the mean
and the interquartile mean (IQM) of the evaluation returns over seeds, each with a
95% stratified-bootstrap interval (`rliable`), and with `--baseline` each agent's
mean minus the baseline's with a 95% Welch t interval and the margin rule's verdict
(`eval/results/verdicts.py`: ahead, comparable, behind or undecided), then one verdict a
row at the largest budget, each checked at the two evaluations before it. A reference
file (`--reference`, format in `eval/results/reference.py`) adds published figures as
rows and marks, and the scores the aggregate over tasks divides by (default: the best
agent's mean on each task). Writes `<out>.md` and `<out>.png`. The machinery is
`eval/results/`; this file is its command line.
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.arguments import OneLineParser  # noqa: E402
from eval.plot import RunError, find_runs, has_rows, load_groups  # noqa: E402
from eval.results import comparisons as cmp  # noqa: E402
from eval.results.figures import figure  # noqa: E402
from eval.results.published import against_references  # noqa: E402
from eval.results.reference import load_reference  # noqa: E402
from eval.results.tables import results, tables  # noqa: E402


def reading(groups, step: int | None, baseline: str, reference=None) -> str:
    """Every agent against `baseline` at `step` (default: each task's last evaluation), one verdict a row, and
    the baseline against the reference's figures."""
    tasks = results(groups, [step] if step else None, baseline)
    rows = [
        r
        for task in tasks
        for agent in sorted(task.differences)
        if (r := cmp.comparison(groups, task.env, agent, baseline, task.step))
    ]
    text = cmp.table(rows)
    if reference is not None:
        text += "\n" + against_references(tasks, baseline, reference.published)
    return text


def _check_writable(out: str) -> None:
    """Makes `--out`'s folder, and refuses (OSError, one line) one that cannot take the two files."""
    folder = os.path.dirname(os.path.abspath(out))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise OSError(
            f"--out {out}: its folder {folder} cannot be made ({error.strerror}): choose another --out."
        ) from None
    if not os.access(folder, os.W_OK):
        raise OSError(f"--out {out}: its folder {folder} is not writable: choose another --out.")


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="sweeps' --dir, or any folders of runs")
    parser.add_argument("--steps", type=int, nargs="*", help="step budgets (default: the last evaluation)")
    parser.add_argument("--reference", help="a JSON file of published figures and normalising scores")
    parser.add_argument("--baseline", help="an agent to compare the others against (e.g. sac)")
    parser.add_argument("--out", help="output stem (default: <first dir>/results)")
    args = parser.parse_args(argv)
    out = args.out or os.path.join(args.dirs[0], "results")
    try:
        _check_writable(out)  # Before the work, not after it.
        bad = [s for s in args.steps or [] if s <= 0]
        if bad:
            raise RunError(f"--steps {bad[0]}: a step budget is a positive number of steps, e.g. --steps 100000.")
        groups = load_groups(find_runs(args.dirs))
        if not any(has_rows(seeds) for seeds in groups.values()):
            raise RunError(f"No evaluation rows under {', '.join(args.dirs)}.")
        reached = {int(x) for seeds in groups.values() for s in seeds for x in s["steps"]}
        missing = [s for s in args.steps or [] if s not in reached]
        if missing:
            raise RunError(
                f"--steps {missing[0]}: no run evaluated at that step (they evaluate at "
                f"{', '.join(map(str, sorted(reached)[:6]))}{', ...' if len(reached) > 6 else ''})."
            )
        reference = load_reference(args.reference) if args.reference else None
        if args.baseline and args.baseline not in {a for _, a in groups}:
            agents = ", ".join(sorted({a for _, a in groups}))
            raise RunError(f"--baseline {args.baseline} is not among the agents found ({agents}).")
    except (RunError, OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    text = tables(groups, args.steps, reference, args.baseline)
    if args.baseline:
        # At the largest budget only: verdicts of several budgets in one table would read as one.
        text += "\n" + reading(groups, max(args.steps) if args.steps else None, args.baseline, reference)
    command = " ".join(["python eval/table.py", *(argv if argv is not None else sys.argv[1:])])
    with open(out + ".md", "w") as f:
        f.write(f"<!-- Generated by: {command} -->\n\n{text}")
    figure(groups, out + ".png", reference, max(args.steps) if args.steps else None)
    print(text, end="")
    print(f"Wrote {out}.md and {out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
