"""Learning curves and a results table from runs' `metrics/eval.csv`.

    python eval/plot.py runs/* [--out curves.png] [--table results.md]

Each RUN_DIR is a run's workdir or a folder holding workdirs (searched for
`config.json`). Runs are grouped by env and agent from their saved configs; each
curve is the mean over seeds with a band of one standard deviation, over the
evaluation steps all seeds share.
"""

from __future__ import annotations

import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from eval.arguments import OneLineParser  # noqa: E402
from launch.loggers import read_rows  # noqa: E402
from launch.training.resolve import CONFIG_JSON, read_config_json  # noqa: E402


class RunError(ValueError):
    """A folder that holds no run."""


ABSURD = 1e30  # A return this large is damage: past any episode's sum of rewards, it overflows a mean of seeds.


def find_runs(paths: list[str]) -> list[str]:
    """Workdirs (folders with `config.json` and `metrics/eval.csv`) under `paths`."""
    runs = []
    for path in paths:
        if not os.path.isdir(path):
            raise RunError(f"{path} is not a folder: expected a run's workdir or a folder of workdirs.")
        found = [root for root, _, files in os.walk(path) if CONFIG_JSON in files and _is_run(root)]
        if not found:
            raise RunError(f"{path} holds no run: expected config.json and metrics/eval.csv in it or below it.")
        runs += sorted(found)
    return runs


def _is_run(folder: str) -> bool:
    """A run's workdir: one with evaluations, or a single seed's config (a run yet to evaluate, in progress);
    a group's own folder (its seeds are the runs) is not."""
    if os.path.exists(os.path.join(folder, "metrics", "eval.csv")):
        return True
    config = read_config_json(folder)
    return config is not None and len(config.get("seeds") or [0]) == 1


def has_rows(seeds: list[dict]) -> list[dict]:
    """The seeds that have evaluated at least once (a run in progress may not have yet)."""
    return [s for s in seeds if len(s["steps"])]


def agent_label(config: dict) -> str:
    """`sspg` or `sac` for an agent's defaults; `<agent>:<variant>` for a run with a variant label (a preset,
    `sspg:official`, or a name of the user's), unless the variant already begins with the agent's name, as
    a sweep arm such as `sac-fixed` does, or the agent is named by an import path (`my_pkg.tqc:TQCConfig`), as a
    sweep arm of an outside agent is: then the variant alone, as its user named it (`tqc`)."""
    variant, name = config.get("variant") or "", config["agent"]["name"]
    if not variant:
        return name
    return variant if variant.startswith(f"{name}-") or ":" in name else f"{name}:{variant}"


def load_groups(runs: list[str]) -> dict[tuple[str, str], list[dict]]:
    """`(env, agent) -> [{"seed", "steps", "returns", "precision"}]` from each run's files.

    A run without evaluations yet is a seed with no rows (`has_rows` leaves it out), so tables count it
    as in progress. Cut rows are dropped with a warning naming the file; a NaN or infinite return is
    refused (RunError naming the file and its row): no statistic is computed over it.
    """
    warn = lambda line: print(line, file=sys.stderr)
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    seen: dict[tuple[str, str, int], str] = {}
    for run in runs:
        config = read_config_json(run)
        if config is None:
            raise RunError(f"{run}/config.json is unreadable: rerun the run, or remove it from the folder.")
        missing = [k for k in ("env", "seed", "agent") if k not in config] or (
            [] if isinstance(config["agent"], dict) and "name" in config["agent"] else ["agent.name"]
        )
        if missing:  # A run's config names its task, seed and agent: this one is of another tool, or damaged.
            raise RunError(
                f"{run}/config.json has no {missing[0]!r}: it is not a run's config (damaged, or another tool's); "
                "restore it, or remove that run from the folder."
            )
        key = (config["env"], agent_label(config), config["seed"])
        if key in seen:  # A folder given twice, or a copy of a run: its seed would count twice.
            raise RunError(
                f"{key[0]} {key[1]} seed {key[2]} is there twice, {seen[key]} and {run}: "
                "give each run once (a folder once, no copies of a sweep's folder)."
            )
        seen[key] = run
        path = os.path.join(run, "metrics", "eval.csv")
        rows = read_columns(path, ("step", "eval_return_mean"), warn) if os.path.exists(path) else []
        steps = numbers(rows, "step").astype(int)
        returns = returns_of(rows, "eval_return_mean", path)
        repeated = [int(x) for x in np.unique(steps) if (steps == x).sum() > 1]
        if repeated:
            raise RunError(
                f"{path}: step {repeated[0]} has {(steps == repeated[0]).sum()} rows; a step's evaluation is one row "
                "(a copied or merged file?): keep one of them, or rerun that run."
            )
        groups[(config["env"], agent_label(config))].append(
            {
                "seed": config["seed"],
                "steps": steps,
                "returns": returns,
                "precision": config.get("precision", "float32"),
                "random": _random_phase(run, config, warn),
                "run": run,
            }
        )
    return dict(groups)


def _random_phase(run: str, config: dict, warn) -> np.ndarray:
    """The returns of a run's training episodes that end by its `start_steps`, when it acts uniformly at random:
    the random policy's return a margin is measured from (none without a train.csv or a random phase)."""
    path = os.path.join(run, "metrics", "train.csv")
    start = config.get("start_steps") or 0
    if not start or not os.path.exists(path):
        return np.array([])
    rows = [r for r in read_columns(path, ("step", "episode_return"), warn) if r["episode_return"] != ""]
    # Every margin's origin: a NaN here would void the page's verdicts, so every row is checked.
    return returns_of(rows, "episode_return", path)[numbers(rows, "step") <= start]


def read_columns(path: str, columns: tuple[str, ...], warn=None) -> list[dict[str, str]]:
    """A metrics CSV's rows (`read_rows`: cut or garbled rows dropped, told to `warn`), refusing a file that lacks
    one of `columns` (RunError naming the file): a header of another tool, or damaged, would read as no rows."""
    header, rows = read_rows(path, warn)
    missing = [c for c in columns if c not in header]
    if missing and (header or os.path.getsize(path)):
        raise RunError(
            f"{path} has no {missing[0]!r} column (a file of another tool, or its header damaged): restore it, or "
            "remove that run from the folder."
        )
    return rows


def numbers(rows: list[dict[str, str]], column: str) -> np.ndarray:
    """`column` of rows read by `read_columns` (which has checked the column is there, and `read_rows` that every
    field is a number), as floats."""
    return np.array([float(r[column]) for r in rows], dtype=float)


def returns_of(rows: list[dict[str, str]], column: str, path: str) -> np.ndarray:
    """`numbers` of a column of returns, refusing (RunError naming the file and the row's step) a NaN, an infinity or
    a value past `ABSURD`: no statistic over it would mean anything."""
    returns = numbers(rows, column)
    bad = np.flatnonzero(~np.isfinite(returns) | (np.abs(returns) >= ABSURD))
    if len(bad):
        raise RunError(
            f"{path}: the row at step {rows[bad[0]].get('step')} has {column} {returns[bad[0]]}, not a finite return "
            f"(beyond +-{ABSURD:g}, no episode's return): no statistic over it would mean anything: rerun that run, or "
            "remove it from the folder."
        )
    return returns


def aggregate(seeds: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps all seeds with evaluations share, and the mean and sample std (ddof 1; 0 for one seed) over those seeds
    at each: every "±" of the pages is a sample standard deviation over seeds."""
    seeds = has_rows(seeds)
    if not seeds:
        return np.array([]), np.array([]), np.array([])
    common = sorted(set.intersection(*(set(s["steps"].tolist()) for s in seeds)))
    values = np.array([[s["returns"][list(s["steps"]).index(t)] for t in common] for s in seeds])
    return np.array(common), values.mean(0), values.std(0, ddof=1) if len(values) > 1 else np.zeros(len(common))


def summary_table(groups) -> str:
    lines = [
        "| env | agent | seeds | steps | final return (mean ± sample std) | best mean return |",
        "|---|---|---|---|---|---|",
    ]
    for (env, agent), seeds in sorted(groups.items()):
        steps, mean, std = aggregate(seeds)
        if len(steps) == 0:
            continue
        lines.append(
            f"| {env} | {agent} | {len(has_rows(seeds))} | {steps[-1]} | {mean[-1]:.1f} ± {std[-1]:.1f} | "
            f"{mean.max():.1f} |"
        )
    return "\n".join(lines) + "\n"


def plot(groups, out: str) -> None:
    """Writes `curves(groups)` to `out`."""
    import matplotlib.pyplot as plt

    fig = curves(groups)
    fig.savefig(out, dpi=120)
    plt.close(fig)


BAND = "band: one std over seeds"  # What each curve's shaded band is, said in every panel's legend.


def curves(groups):
    """One panel per env: each agent's mean over seeds with a band of one standard deviation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({env for env, _ in groups})
    fig, axes = plt.subplots(1, len(envs), figsize=(5 * len(envs), 3.6), squeeze=False)
    for ax, env in zip(axes[0], envs):
        for (e, agent), seeds in sorted(groups.items()):
            if e != env:
                continue
            steps, mean, std = aggregate(seeds)
            if not len(steps):
                continue
            ax.plot(steps, mean, label=f"{agent} (n={len(has_rows(seeds))} seeds)")  # The table's label.
            ax.fill_between(steps, mean - std, mean + std, alpha=0.25)
        ax.set_title(env)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("evaluation return")
        ax.grid(alpha=0.3)
        ax.legend(title=BAND, title_fontsize="small")
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--out", default="curves.png", help="the PNG to write")
    parser.add_argument("--table", help="the markdown table to write (default: next to --out, .md)")
    args = parser.parse_args(argv)
    table_path = args.table or os.path.splitext(args.out)[0] + ".md"
    try:
        groups = load_groups(find_runs(args.runs))
        if not any(has_rows(seeds) for seeds in groups.values()):
            raise RunError(
                f"No evaluation rows in {', '.join(args.runs)}: have the runs reached their first eval_every?"
            )
        for path in (args.out, table_path):
            folder = os.path.dirname(os.path.abspath(path))
            os.makedirs(folder, exist_ok=True)
            if not os.access(folder, os.W_OK):
                raise RunError(f"Cannot write {path}: permission denied.")
    except (RunError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    waiting = sorted(s["run"] for seeds in groups.values() for s in seeds if not len(s["steps"]))
    if waiting:  # In progress: counted nowhere, and said so.
        shown = ", ".join(waiting[:5]) + (f", and {len(waiting) - 5} more" if len(waiting) > 5 else "")
        print(f"note: left out {len(waiting)} run(s) with no evaluation yet (before their first eval_every): {shown}")
    plot(groups, args.out)
    table = summary_table(groups)
    with open(table_path, "w") as f:
        f.write(f"<!-- Generated by: python eval/plot.py {' '.join(args.runs)} --out {args.out} -->\n\n{table}")
    print(table, end="")
    print(f"Wrote {args.out} and {table_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
