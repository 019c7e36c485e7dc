"""What each arm's learner reports at a step budget (train.csv), read once for the tables and readings that use it.

`learner_stats(dirs, step)` gives, per (task, arm), the mean over seeds of the last training
episode's learner metrics before `step`: alpha, entropy, Q, the share of log-std entries at their
upper clamp and the largest pre-tanh mean, with the entropy a learned alpha is tuned toward.
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

METRICS = ("alpha", "entropy", "q", "log_std_at_max", "mu_abs_max")  # train.csv columns averaged over seeds.


@dataclasses.dataclass(frozen=True)
class LearnerStats:
    """One arm's learner on one task at a budget: means over `seeds` of its last training episode's row."""

    seeds: int
    action_dims: int
    alpha: float
    entropy: float
    q: float
    log_std_at_max: float  # nan where the agent logs none (TD3).
    mu_abs_max: float
    target: float | None  # The entropy a learned alpha is tuned toward; None for a fixed alpha.
    gaussian: bool  # Its entropy is the pre-tanh Gaussian's (`entropy_estimator="gaussian"`), unbounded by A log 2.

    @property
    def uniform_entropy(self) -> float:
        """The entropy of the uniform policy on [-1, 1]^A: A log 2."""
        return self.action_dims * math.log(2)


def learner_stats(dirs: list[str], step: int) -> dict[tuple[str, str], LearnerStats]:
    """`{(env, arm): LearnerStats}` from the runs under `dirs` whose training reached `step`.

    A seed counts when its last episode before `step` (an episode is at most 1000 steps) ends within
    1000 steps of it, so a seed short of the budget is left out.
    """
    import environments
    from eval.plot import agent_label, find_runs
    from launch.loggers import read_rows
    from launch.training.resolve import read_config_json

    rows: dict[tuple[str, str], list[dict]] = {}
    configs: dict[tuple[str, str], dict] = {}
    for run in find_runs(dirs):
        config = read_config_json(run)
        _, train = read_rows(os.path.join(run, "metrics", "train.csv"))
        last = [r for r in train if int(float(r["step"])) <= step]
        if config and last and int(float(last[-1]["step"])) >= step - 1000:
            key = (config["env"], agent_label(config))
            rows.setdefault(key, []).append(last[-1])
            configs[key] = config["agent"]
    dims = {env: environments.make(env, seed=0).action_spec().shape[0] for env, _ in rows}
    out = {}
    for key, seeds in rows.items():
        agent = configs[key]
        target = None
        if agent.get("tune_alpha"):
            goal = agent.get("target_entropy")
            target = float(-dims[key[0]] if goal is None else goal)
        out[key] = LearnerStats(
            seeds=len(seeds),
            action_dims=dims[key[0]],
            **{name: _mean(seeds, name) for name in METRICS},
            target=target,
            gaussian=agent.get("entropy_estimator") == "gaussian",
        )
    return out


def _mean(seeds: list[dict], key: str) -> float:
    values = [float(r[key]) for r in seeds if r.get(key) not in (None, "")]
    return float(np.mean(values)) if values else math.nan
