"""Builds an agent (`sspg` or `sac`) from its config and an environment's specs.

Both agents get the same replay, adder, actor and loop; only the learner differs,
so a comparison between them is a comparison of the algorithms.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import dm_env

from agents.actors import FeedForwardActor
from agents.adders import NStepTransitionAdder
from agents.agent import Agent
from agents.replay import ReplayBuffer
from agents.sac import SACConfig, SACLearner
from agents.sspg import SSPGConfig, SSPGLearner

AGENTS = {"sspg": (SSPGConfig, SSPGLearner), "sac": (SACConfig, SACLearner)}
_NOT_LEARNER_ARGS = ("name", "n_step", "replay_size", "min_replay", "updates_per_step")


def default_config(name: str) -> dict[str, Any]:
    """The defaults of agent `name` as a plain dict."""
    return dataclasses.asdict(_config_class(name)())


def _config_class(name: str):
    if name not in AGENTS:
        raise ValueError(f"Unknown agent {name!r}: expected one of {', '.join(AGENTS)} (config field agent.name).")
    return AGENTS[name][0]


def make_config(values: dict[str, Any]):
    """A typed agent config from a dict; unknown fields are refused by name."""
    cls = _config_class(values.get("name", "sspg"))
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(
            f"Agent {cls.name!r} has no field(s) {', '.join(unknown)}; its fields are {', '.join(sorted(known))}."
        )
    values = dict(values)
    if "hidden" in values:
        values["hidden"] = tuple(values["hidden"])
    return cls(**values)


def make_agent(
    config,
    environment: dm_env.Environment,
    *,
    seed: int = 0,
    start_steps: int = 10_000,
    device: str = "cpu",
) -> Agent:
    """An agent for `environment`'s specs.

    Args:
      config: an `SSPGConfig`/`SACConfig`, or a dict for `make_config`.
      environment: gives the observation and action sizes.
      seed: seeds replay sampling and the random warm-up actions.
      start_steps: environment steps of uniform random actions before the policy acts.
      device: where the networks live ("cpu", "cuda", ...).
    """
    if isinstance(config, dict):
        config = make_config(config)
    if config.batch_size > config.replay_size:
        raise ValueError(
            f"batch_size ({config.batch_size}) is larger than the replay capacity ({config.replay_size}); "
            "lower agent.batch_size or raise agent.replay_size."
        )
    obs_dim = environment.observation_spec().shape[0]
    action_shape = environment.action_spec().shape
    replay = ReplayBuffer(config.replay_size, obs_dim, action_shape[0], seed=seed, device=device)
    learner_args = {k: v for k, v in dataclasses.asdict(config).items() if k not in _NOT_LEARNER_ARGS}
    learner = AGENTS[config.name][1](obs_dim, action_shape[0], replay, device=device, **learner_args)
    adder = NStepTransitionAdder(replay, n_step=config.n_step, gamma=config.gamma)
    actor = FeedForwardActor(learner.policy, adder)
    return Agent(
        actor,
        learner,
        replay,
        action_shape=action_shape,
        start_steps=start_steps,
        min_replay=config.min_replay,
        batch_size=config.batch_size,
        updates_per_step=config.updates_per_step,
        seed=seed,
    )
