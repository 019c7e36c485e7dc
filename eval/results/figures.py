"""A sweep's figure: one panel per task, each agent's mean evaluation return with its 95% bootstrap band,
reference figures as marks, one legend for all."""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np

from eval.plot import has_rows
from eval.results.reference import Reference
from eval.results.stats import at, mean_band


def figure(groups, out: str, reference: Reference | None = None, budget: int | None = None) -> None:
    """Writes `draw`'s figure to `out`."""
    import matplotlib.pyplot as plt

    fig = draw(groups, reference, budget)
    fig.savefig(out, dpi=110, bbox_inches="tight")  # A legend wider than one panel is kept whole.
    plt.close(fig)


LEGEND_WIDTH = 70  # Characters a line of a published set's legend label holds: under a panel's width in small text.


def _steps(step: int) -> str:
    return f"{step // 1000}k" if step % 1000 == 0 else str(step)


def draw(groups, reference: Reference | None = None, budget: int | None = None):
    """One panel per env (mean and 95% band per agent, published figures as marks) and one legend for all.

    Each agent and each published set keeps its colour in every panel, so panels read against each other.
    Published figures past `budget` (the table's largest) are another table's and are left out: a mark at
    300k would squeeze a 100k table's curves into a third of each panel.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    reference = reference or Reference({}, ())
    envs = sorted({env for env, _ in groups})
    agents = sorted({agent for _, agent in groups})
    palette = plt.get_cmap("tab10").colors
    colour = {agent: palette[i % len(palette)] for i, agent in enumerate(agents)}
    agent_labels = {}  # With the seeds each agent has: one count, or the fewest-most over its panels.
    for a in agents:
        n = sorted({len(has_rows(s)) for (_, b), s in groups.items() if b == a})
        agent_labels[a] = f"{a} (n={n[0]})" if len(n) == 1 else f"{a} (n={n[0]}-{n[-1]})"
    published = [p for p in reference.published if budget is None or p.step <= budget]
    named = [(p.agent, p.source) for p in published]  # Sets that differ only in their budget name it.
    rows = (len(envs) + 2) // 3  # At most 3 panels a row, the rows filled evenly (4 tasks: 2 x 2).
    cols = (len(envs) + rows - 1) // rows
    # A legend column is a panel wide (5 in, about 70 characters of small text with the mark): the sources'
    # long names wrap inside it rather than widening the figure past its panels.
    budgets = [f" at {_steps(p.step)}" if named.count((p.agent, p.source)) > 1 else "" for p in published]
    published_labels = [
        textwrap.fill(f"{p.agent}{at}, {p.kind} ({p.source})", width=LEGEND_WIDTH) for p, at in zip(published, budgets)
    ]
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.4 * rows + 0.8), squeeze=False)
    handles: dict[str, Any] = {}
    for ax, env in zip(axes.flat, envs):
        for (e, agent), seeds in sorted(groups.items()):
            seeds = has_rows(seeds)
            if e != env or not seeds:
                continue
            common = sorted(set.intersection(*(set(s["steps"].tolist()) for s in seeds)))
            values = np.stack([at(seeds, t) for t in common], axis=1)  # [seeds, steps]
            band = mean_band(values)  # The mean's 95% bootstrap interval at each step: [steps, (low, high)].
            (line,) = ax.plot(common, values.mean(0), color=colour[agent], label=agent)
            handles[agent_labels[agent]] = line
            ax.fill_between(common, band[:, 0], band[:, 1], color=colour[agent], alpha=0.25)
        for j, p in enumerate(published):
            if env in p.scores:
                mean, spread = p.scores[env]
                mark = palette[(len(agents) + j) % len(palette)]
                handles[published_labels[j]] = ax.errorbar(
                    [p.step], [mean], yerr=spread, fmt="xD^sv"[j % 5], color=mark, capsize=3, markersize=6
                )
        ax.set_title(env)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("evaluation return")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(envs) :]:
        ax.axis("off")
    # Agents first, then the published sets, each in its own order (not the order the panels first show them).
    labels = [k for k in [*agent_labels.values(), *published_labels] if k in handles]
    ncol = min(cols, len(labels))  # A column of the legend a panel wide: the published sets' labels are long.
    legend = fig.legend(
        [handles[k] for k in labels],
        labels,
        loc="lower center",
        ncol=ncol,
        fontsize="small",
        title="line: mean over seeds; band: its 95% bootstrap interval",
        title_fontsize="small",
    )
    fig.canvas.draw()  # The legend's height as drawn (wrapped labels take several lines) is what the panels leave.
    legend_height = legend.get_window_extent().height / fig.dpi
    fig.tight_layout(rect=(0, (legend_height + 0.1) / fig.get_size_inches()[1], 1, 1))
    return fig
