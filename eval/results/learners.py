"""What each arm's learner reports at a step budget (train.csv), read once for the tables that use it.

`learner_stats(dirs, step)` gives, per (task, arm), the mean over seeds of the last training
episode's learner metrics before `step`: alpha, entropy, Q, the share of log-std entries at their
upper clamp and the largest pre-tanh mean, with the entropy a learned alpha is tuned toward.
"""

from __future__ import annotations

import dataclasses
import math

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

    A seed counts by `training.last_episode`'s rule, so a seed short of the budget is left out.
    """
    import environments
    from eval.plot import agent_label, find_runs
    from eval.results.training import episodes, last_episode

    rows: dict[tuple[str, str], list[dict]] = {}
    configs: dict[tuple[str, str], dict] = {}
    for run in find_runs(dirs):
        config, train = episodes(run)
        if config and (last := last_episode(train, step)):
            key = (config["env"], agent_label(config))
            rows.setdefault(key, []).append(last)
            configs[key] = config["agent"]
    dims = {env: environments.make(env, seed=0).action_spec().shape[0] for env, _ in rows}
    out = {}
    for key, seeds in rows.items():
        agent = configs[key]
        target = None
        if agent.get("tune_alpha"):
            goal, scale = agent.get("target_entropy"), agent.get("target_entropy_scale", 1.0)
            target = float(-scale * dims[key[0]] if goal is None else goal)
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


def learners_table(stats: dict[tuple[str, str], LearnerStats], step: int) -> str:
    """What each agent's learner reports at `step` (`learner_stats`), beside the entropy of a uniform policy.

    A policy whose entropy stays at the uniform maximum (A x log 2 on [-1, 1]^A) has not left random
    actions: with a fixed alpha of 0.2, `alpha * H` per step is then of the order of a DMC step's reward.
    """
    if not stats:
        return ""
    lines = [
        f"What the learners report at the last training episode before {step} steps (train.csv, mean over "
        "seeds); the uniform policy's entropy on [-1, 1]^A is A log 2; `log-std at bound` is the share of "
        "pre-tanh log-std entries at their upper clamp, `max abs mu` the largest pre-tanh mean; `target` is "
        "the entropy a learned alpha is tuned toward (-|A| unless set; `-` for a fixed alpha), and `above "
        "target` the entropy minus it (SSPG's is `H(.|s')`, SAC's the current state's):\n",
        "| task | agent | seeds | alpha | entropy | target | above target | uniform entropy | below uniform | "
        "log-std at bound | max abs mu | Q |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    near_uniform, gaussian = [], sorted({agent for (_, agent), st in stats.items() if st.gaussian})
    for (env, agent), st in sorted(stats.items()):
        below = "-"
        if not st.gaussian:
            gap = st.uniform_entropy - st.entropy  # In nats; a differential entropy can be negative, so no ratio.
            below = f"{gap:.2f}"
            if gap <= 0.05 * st.uniform_entropy:
                near_uniform.append(f"{agent} on {env.removeprefix('dmc:')} ({gap:.2f} nats below)")
        extra = " | ".join(
            "-" if math.isnan(v) else f"{v:{f}}" for v, f in ((st.log_std_at_max, ".2f"), (st.mu_abs_max, ".3g"))
        )
        target, above = "-", "-"
        if st.target is not None:
            target, above = f"{st.target:g}", f"{st.entropy - st.target:+.2f}"
        lines.append(
            f"| {env} | {agent} | {st.seeds} | {st.alpha:.3g} | {st.entropy:.2f} | {target} | {above} | "
            f"{st.uniform_entropy:.2f} | {below} | {extra} | {st.q:.1f} |"
        )
    where = "; ".join(near_uniform) or "none"
    lines.append(
        "\nPolicies within 5% of the uniform entropy at that point, so still acting close to uniformly at "
        f"random in training: {where}.\n"
    )
    if gaussian:
        lines.append(
            f"{', '.join(gaussian)} reports the entropy of its pre-tanh Gaussian "
            '(`agent.entropy_estimator="gaussian"`, the authors\' choice), which A log 2 does not bound, so '
            "no gap is given.\n"
        )
    return "\n".join(lines)
