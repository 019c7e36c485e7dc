"""The environment loop: runs an actor in an environment and reports each episode."""

from __future__ import annotations

import time
from collections.abc import Callable

import dm_env
import numpy as np

from agents.core import Actor

StepHook = Callable[[int], None]
StopHook = Callable[[], bool]


class EnvironmentLoop:
    """Drives `actor` in `environment` (after Acme's `EnvironmentLoop`).

    Args:
      environment: a dm_env environment.
      actor: selects actions and observes timesteps; `update()` is called after each step
        when `should_update` (that is where an `Agent` learns).
      should_update: call `actor.update()` after every step.

    `total_steps` and `total_episodes` count everything this loop ran (a checkpoint
    restores them).
    """

    def __init__(self, environment: dm_env.Environment, actor: Actor, *, should_update: bool = True):
        self._env = environment
        self._actor = actor
        self._should_update = should_update
        self.total_steps = 0
        self.total_episodes = 0

    def run_episode(
        self, max_steps: int | None = None, *, on_step: StepHook | None = None, should_stop: StopHook | None = None
    ) -> dict:
        """One episode (or `max_steps` of one); returns return, length and steps per second.

        Args:
          max_steps: cut the episode after this many steps.
          on_step: called with the total step count after every step (evaluation, logging).
          should_stop: polled after every step; True ends the episode there (e.g. on SIGTERM).
        """
        start = time.perf_counter()
        timestep = self._env.reset()
        self._actor.observe_first(timestep)
        episode_return, length = 0.0, 0
        while not timestep.last() and (max_steps is None or length < max_steps):
            action = self._actor.select_action(timestep.observation)
            timestep = self._env.step(action)
            self._actor.observe(action, timestep)
            if self._should_update:
                self._actor.update()
            episode_return += float(timestep.reward)
            length += 1
            if on_step is not None:
                on_step(self.total_steps + length)
            if should_stop is not None and should_stop():
                break
        self.total_steps += length
        self.total_episodes += 1
        elapsed = time.perf_counter() - start
        return {
            "episode_return": episode_return,
            "episode_length": length,
            "steps_per_second": length / elapsed if elapsed > 0 else float("inf"),
            "total_steps": self.total_steps,
            "total_episodes": self.total_episodes,
            "complete": timestep.last(),
        }

    def run(
        self,
        num_episodes: int | None = None,
        num_steps: int | None = None,
        *,
        on_step: StepHook | None = None,
        on_episode: Callable[[dict], None] | None = None,
        should_stop: StopHook | None = None,
    ) -> list[dict]:
        """Runs until `num_episodes` episodes or `num_steps` steps, whichever comes first.

        With `num_steps`, the last episode is cut where the count is reached, so exactly
        `num_steps` steps are taken. With neither, runs until `should_stop`.

        Args:
          num_episodes, num_steps: when to stop.
          on_step: as in `run_episode`.
          on_episode: called with each episode's result, after the counters count it.
          should_stop: as in `run_episode`; also ends the run.
        """
        results: list[dict] = []
        start_steps = self.total_steps
        while num_episodes is None or len(results) < num_episodes:
            remaining = None if num_steps is None else num_steps - (self.total_steps - start_steps)
            if remaining is not None and remaining <= 0:
                break
            result = self.run_episode(max_steps=remaining, on_step=on_step, should_stop=should_stop)
            results.append(result)
            if on_episode is not None:
                on_episode(result)
            if should_stop is not None and should_stop():
                break
        return results


def evaluate(environment: dm_env.Environment, actor: Actor, num_episodes: int) -> np.ndarray:
    """Returns of `num_episodes` whole episodes of `actor`, without learning."""
    loop = EnvironmentLoop(environment, actor, should_update=False)
    return np.array([loop.run_episode()["episode_return"] for _ in range(num_episodes)])
