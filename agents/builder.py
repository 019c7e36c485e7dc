"""Builds an agent from its config and an environment's specs, and its evaluation actor from a checkpoint.

Every agent gets the same replay, adder, actor and loop; only the learner differs,
so a comparison between SSPG and SAC is a comparison of the algorithms. What is
inside an agent's saved state is known here and in the agent's classes only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import dm_env

from agents import registry
from agents.actors import FeedForwardActor
from agents.adders import NStepTransitionAdder
from agents.agent import Agent
from agents.config import AgentConfig
from agents.networks import seed_slice
from agents.replay import ReplayBuffer


def _sizes(environment: dm_env.Environment) -> tuple[int, tuple[int, ...]]:
    return environment.observation_spec().shape[0], tuple(environment.action_spec().shape)


def make_agent(
    config: AgentConfig | dict[str, Any],
    environment: dm_env.Environment,
    *,
    seeds: Sequence[int] = (0,),
    start_steps: int = 10_000,
    device: str = "cpu",
    precision: str = "float32",
    compile: bool = False,
) -> Agent:
    """An agent of K = len(seeds) independent seeds for `environment`'s specs.

    Args:
      config: an agent config (e.g. `SSPGConfig`), or an `agent` sub-config dict for
        `registry.resolve` (`{"name": "sac", ...}`).
      environment: gives the observation and action sizes (one of the group's, all alike).
      seeds: one per member of the group; seed k's weights, noise, replay sampling and
        warm-up actions come from `seeds[k]` alone.
      start_steps: environment steps of uniform random actions before the policy acts.
      device: where the networks live ("cpu", "cuda", ...).
      precision: "float32", or "bfloat16" for the update's matmuls.
      compile: run the learner's update as one compiled graph (`agents.compiled`).
    """
    if isinstance(config, dict):
        config = registry.resolve(config)
    obs_dim, action_shape = _sizes(environment)
    replay = ReplayBuffer(config.replay_size, obs_dim, action_shape[0], seeds=seeds, device=device)
    learner_class = registry.learner_class(config)
    learner = learner_class(
        obs_dim,
        action_shape[0],
        replay,
        config,
        device=device,
        seeds=tuple(seeds),
        precision=precision,
        compile=compile,
    )
    adders = [NStepTransitionAdder(replay, n_step=config.n_step, gamma=config.gamma, lane=k) for k in range(len(seeds))]
    actor = FeedForwardActor(learner.policy, adders)
    return Agent(
        actor,
        learner,
        replay,
        adders,
        action_shape=action_shape,
        seeds=seeds,
        start_steps=start_steps,
        min_replay=start_steps if config.min_replay is None else config.min_replay,  # None: after the random phase.
        batch_size=config.batch_size,
        updates_per_step=config.updates_per_step,
    )


def evaluation_actor(
    config: AgentConfig,
    environment: dm_env.Environment,
    agent_state: dict[str, Any],
    device: str = "cpu",
    seed_index: int = 0,
) -> FeedForwardActor:
    """The deterministic actor of one seed of a saved agent, without its replay or critics.

    Args:
      config: the agent config the state was saved with.
      environment: gives the observation and action sizes.
      agent_state: what `Agent.state_dict()` returned (e.g. a checkpoint's "agent" entry).
      device: where the policy lives.
      seed_index: which seed of the saved group (0 for a single run).
    """
    learner = registry.learner_class(config)
    obs_dim, action_shape = _sizes(environment)
    policy = learner.make_policy(obs_dim, action_shape[0], config)
    policy.load_state_dict(seed_slice(learner.policy_state(Agent.learner_state(agent_state)), seed_index))
    return FeedForwardActor(policy.to(device).eval(), deterministic=True)
