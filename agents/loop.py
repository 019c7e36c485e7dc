"""The environment loop: K environments, one per seed, stepped in lockstep by one actor.

A single run is a group of one. Each environment resets on its own when its episode
ends, so the seeds' episodes need not line up; the loop's state (`state_dict`) holds
each episode in progress as the environment's random state at its reset and the
actions since, and `load_state_dict` replays them, so a run resumes mid-episode exactly.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import dm_env
import numpy as np
import torch

from agents.core import Actor

StepHook = Callable[[int], None]
StopHook = Callable[[], bool]


class ReplayMismatch(RuntimeError):
    """An environment did not replay its episode in progress to the saved observation."""


@dataclasses.dataclass
class _Episode:
    start_rng: dict | None  # The environment's random state just before this episode's reset.
    timestep: dm_env.TimeStep  # The latest.
    actions: list[np.ndarray]
    episode_return: float
    started: float  # perf_counter() when it (or its resumption) began.


def _as_list(environments) -> list:
    return [environments] if isinstance(environments, dm_env.Environment) else list(environments)


class EnvironmentLoop:
    """Drives one environment per seed with `actor` (after Acme's `EnvironmentLoop`).

    Args:
      environments: K dm_env environments (or one), environment k for seed k.
      actor: selects every seed's action at once and observes the timesteps; `update()`
        is called once per lockstep step when `should_update` (that is where an `Agent` learns).
      should_update: call `actor.update()` after every step.

    `total_steps` counts lockstep steps (each seed's steps), `total_episodes` each seed's
    finished episodes; a checkpoint restores both and the episodes in progress.
    """

    def __init__(self, environments, actor: Actor, *, should_update: bool = True):
        self._envs = _as_list(environments)
        self._actor = actor
        self._should_update = should_update
        self.total_steps = 0
        self.total_episodes = [0] * len(self._envs)
        self._episodes: list[_Episode | None] = [None] * len(self._envs)

    def _begin(self, k: int) -> None:
        env = self._envs[k]
        start_rng = env.rng_state() if hasattr(env, "rng_state") else None
        timestep = env.reset()
        self._actor.observe_first(timestep, k)
        self._episodes[k] = _Episode(start_rng, timestep, [], 0.0, time.perf_counter())

    def run(
        self,
        num_episodes: int | None = None,
        num_steps: int | None = None,
        *,
        on_step: StepHook | None = None,
        on_episode: Callable[[dict], None] | None = None,
        should_stop: StopHook | None = None,
    ) -> list[dict]:
        """Steps every environment until `num_episodes` episodes end (all seeds counted) or `num_steps` steps.

        An episode cut by `num_steps` or `should_stop` stays in progress: the next `run`
        (or a run resumed from a checkpoint) continues it. With neither, runs until `should_stop`.

        Args:
          num_episodes, num_steps: when to stop.
          on_step: called with the step count after every lockstep step (evaluation,
            checkpoints); every seed whose episode ended has already reset.
          on_episode: called with each finished episode's result (its `seed` is the index
            in the group), before `on_step` of the step it ended on: a checkpoint at that
            step comes after the episode's row.
          should_stop: polled after every step; True ends the run there (e.g. on SIGTERM).

        Returns:
          The finished episodes' results: seed, episode_return, episode_length,
          steps_per_second, total_steps, total_episodes (that seed's).
        """
        results: list[dict] = []
        target = None if num_steps is None else self.total_steps + num_steps
        for k, episode in enumerate(self._episodes):
            if episode is None:
                self._begin(k)
        while (target is None or self.total_steps < target) and (num_episodes is None or len(results) < num_episodes):
            observations = np.stack([episode.timestep.observation for episode in self._episodes])
            actions = self._actor.select_action(observations)
            timesteps = [env.step(action) for env, action in zip(self._envs, actions)]
            self._actor.observe(actions, timesteps)
            if self._should_update:
                self._actor.update()
            self.total_steps += 1
            finished = []
            for k, (episode, timestep, action) in enumerate(zip(self._episodes, timesteps, actions)):
                episode.actions.append(action)
                episode.timestep = timestep
                episode.episode_return += float(timestep.reward)
                if timestep.last():
                    self.total_episodes[k] += 1
                    finished.append(self._result(k, episode))
                    self._begin(k)
            for result in finished:
                results.append(result)
                if on_episode is not None:
                    on_episode(result)
            if on_step is not None:
                on_step(self.total_steps)
            if should_stop is not None and should_stop():
                break
        return results

    def _result(self, k: int, episode: _Episode) -> dict[str, Any]:
        elapsed = time.perf_counter() - episode.started
        length = len(episode.actions)
        return {
            "seed": k,
            "episode_return": episode.episode_return,
            "episode_length": length,
            "steps_per_second": length / elapsed if elapsed > 0 else float("inf"),
            "total_steps": self.total_steps,
            "total_episodes": self.total_episodes[k],
        }

    def state_dict(self) -> dict[str, Any]:
        """Counters, and each episode in progress as its start's random state, actions and observation."""
        episodes = []
        for episode in self._episodes:
            if episode is None:
                episodes.append(None)
                continue
            if episode.start_rng is None:
                raise TypeError("An environment without rng_state() cannot be checkpointed mid-episode.")
            actions = np.stack(episode.actions) if episode.actions else np.zeros((0, 0), np.float32)
            episodes.append(
                {
                    "start_rng": episode.start_rng,
                    "actions": torch.from_numpy(actions.astype(np.float32)),
                    "episode_return": episode.episode_return,
                    "observation": torch.from_numpy(np.array(episode.timestep.observation, np.float32)),
                }
            )
        return {"total_steps": self.total_steps, "total_episodes": list(self.total_episodes), "episodes": episodes}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restores the counters and replays each episode in progress to where it was saved.

        Raises:
          ReplayMismatch: an environment reached another observation (another simulator build).
        """
        self.total_steps = int(state["total_steps"])
        self.total_episodes = [int(n) for n in state["total_episodes"]]
        for k, (env, saved) in enumerate(zip(self._envs, state["episodes"])):
            if saved is None:
                self._episodes[k] = None
                continue
            env.set_rng_state(saved["start_rng"])
            timestep = env.reset()
            actions = list(saved["actions"].numpy())
            for action in actions:
                timestep = env.step(action)
            if not np.array_equal(np.asarray(timestep.observation, np.float32), saved["observation"].numpy()):
                raise ReplayMismatch(
                    f"environment {k} did not replay its episode to the saved observation (was the simulator "
                    "changed?): resume on the machine and packages that wrote the checkpoint."
                )
            self._episodes[k] = _Episode(
                saved["start_rng"], timestep, actions, float(saved["episode_return"]), time.perf_counter()
            )


def evaluate(environments, actor: Actor, num_episodes: int, should_stop: StopHook | None = None) -> np.ndarray | None:
    """Returns of `num_episodes` whole episodes per environment, `[K, num_episodes]`, without learning.

    The K environments step in lockstep with one `select_action` for all; one that has
    finished its episodes waits for the rest. `should_stop` is polled after every step:
    True abandons the evaluation there and returns None (a stop during a long evaluation).
    """
    envs = _as_list(environments)
    returns = np.zeros((len(envs), num_episodes))
    done = [0] * len(envs)
    timesteps = [env.reset() for env in envs]
    totals = [0.0] * len(envs)
    while min(done) < num_episodes:
        actions = actor.select_action(np.stack([t.observation for t in timesteps]))
        for k, (env, action) in enumerate(zip(envs, actions)):
            if done[k] >= num_episodes:
                continue
            timestep = env.step(action)
            totals[k] += float(timestep.reward)
            if timestep.last():
                returns[k, done[k]] = totals[k]
                done[k] += 1
                totals[k] = 0.0
                if done[k] < num_episodes:
                    timestep = env.reset()
            timesteps[k] = timestep
        if should_stop is not None and should_stop():
            return None
    return returns
