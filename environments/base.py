"""The dm_env contract shared by both families: specs, actions, episode bookkeeping.

Each family module (`dmc`, `gym_adapter`) only says how to reset its simulator and
how to apply one action in the task's own units; everything the agent relies on
lives here once: actions in [-1, 1] rescaled to the task's bounds, action repeat,
the time-limit override, FIRST/MID/LAST with the right discounts, and step()
after LAST starting a new episode.
"""

from __future__ import annotations

import abc
import math

import dm_env
import numpy as np
from dm_env import specs

_MID, _LAST = dm_env.StepType.MID, dm_env.StepType.LAST
_ZERO, _ONE = np.float32(0.0), np.float32(1.0)


class NonFiniteStep(ValueError):
    """A task returned a NaN or infinite reward or observation, or one of another size: the message says which."""


def _check_finite(name: str, what: str, value, episode_step: int) -> None:
    # The door every number passes: one reduction per step, about a microsecond (guard_cost.py).
    if not np.isfinite(value).all():
        shown = value if np.ndim(value) == 0 else f"{int(np.sum(~np.isfinite(value)))} non-finite entries"
        raise NonFiniteStep(f"{name} returned a non-finite {what} ({shown}) at step {episode_step} of its episode")


def _check_shape(name: str, obs: np.ndarray, size: int, episode_step: int) -> None:
    # At the same door: a task whose observation changes size would fail deep inside the replay instead.
    if obs.shape != (size,):
        raise NonFiniteStep(
            f"{name} returned an observation of shape {obs.shape} at step {episode_step} of its episode, where its "
            f"spec says ({size},): a task's observation keeps one size"
        )


class TaskEnvironment(dm_env.Environment, abc.ABC):
    """A task with a flat float32 observation and actions in [-1, 1].

    Discounts: a termination gives LAST with discount 0, a time-limit end LAST with
    discount 1, both at once discount 0. Rewards and discounts are float32 scalars.
    A NaN or infinite reward or observation raises `NonFiniteStep`: nothing non-finite
    reaches an agent, a replay or a metrics file.
    """

    def __init__(
        self,
        name: str,
        observation_size: int,
        action_minimum: np.ndarray,
        action_maximum: np.ndarray,
        *,
        action_repeat: int = 1,
        time_limit: int | None = None,
    ):
        self.name = name
        self._action_repeat = action_repeat
        self._time_limit = time_limit
        low = np.asarray(action_minimum, np.float64)
        high = np.asarray(action_maximum, np.float64)
        self._action_scale = (high - low) / 2.0
        self._action_offset = (high + low) / 2.0
        self._unit_bounds = bool(np.all(low == -1.0) and np.all(high == 1.0))
        self._observation_size = observation_size
        self._obs_spec = specs.Array((observation_size,), np.float32, "observation")
        self._act_spec = specs.BoundedArray(low.shape, np.float32, -1.0, 1.0, "action")
        self._reward_spec = specs.Array((), np.float32, "reward")
        self._discount_spec = specs.BoundedArray((), np.float32, 0.0, 1.0, "discount")
        self._action_shape = self._act_spec.shape
        self._needs_reset = True
        self._episode_steps = 0

    # --- What each family provides -------------------------------------------------

    @abc.abstractmethod
    def _reset_task(self) -> np.ndarray:
        """Starts an episode; returns the flat float32 observation."""

    @abc.abstractmethod
    def _step_task(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool]:
        """Applies one action in the task's units: `(obs, reward, terminated, truncated)`."""

    @abc.abstractmethod
    def render(self, height: int = 480, width: int = 640, camera: int | str | None = None) -> np.ndarray:
        """An RGB frame `(height, width, 3)` uint8 of the current state, off-screen."""

    @property
    def episode_limit(self) -> int | None:
        """Agent steps after which an episode is cut (a time limit), or None where it never is.

        `time_limit` when given; otherwise the task's own (`_own_limit`).
        """
        if self._time_limit is not None:
            return self._time_limit
        own = self._own_limit()
        return None if own is None else math.ceil(own / self._action_repeat)

    def _own_limit(self) -> int | None:
        """The task's own time limit in its environment steps (before action repeat), or None."""
        return None

    @abc.abstractmethod
    def _camera_model(self):
        """The `mujoco.MjModel` whose cameras `render` can use; None for a task that has no cameras."""

    def _max_frame_size(self) -> tuple[int, int]:
        """The largest `(height, width)` `render` accepts (the model's off-screen buffer)."""
        vis = self._camera_model().vis.global_
        return vis.offheight, vis.offwidth

    def check_render(self, height: int, width: int, camera: int | str | None) -> int | str | None:
        """Refuses a frame size or camera `render` cannot use; returns the camera as `render` takes it.

        Args:
          height, width: even positive pixel counts within the off-screen buffer.
          camera: a camera name or id of the model, -1 for the free camera, None for the default;
            a string of digits (from a command line) is read as an id.

        Raises:
          ValueError: naming what is wrong and what would work.
        """
        max_h, max_w = self._max_frame_size()
        if not (0 < height <= max_h and 0 < width <= max_w) or height % 2 or width % 2:
            raise ValueError(
                f"{self.name}: frame size {width}x{height} is not possible: width and height must be even, "
                f"positive and at most {max_w}x{max_h} (the model's off-screen buffer)."
            )
        if camera is None:
            return None
        import mujoco

        model = self._camera_model()
        if model is None:
            raise ValueError(f"{self.name} draws itself and has no cameras to choose: leave --camera out.")
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) or str(i) for i in range(model.ncam)]
        listed = ", ".join(f"{i} ({n})" for i, n in enumerate(names)) or "none besides -1"
        if isinstance(camera, str) and camera.lstrip("-").isdigit():
            camera = int(camera)
        if isinstance(camera, int):
            if -1 <= camera < model.ncam:
                return camera
            raise ValueError(f"{self.name}: no camera {camera}; its cameras are -1 (free), {listed}.")
        if camera in names:
            return camera
        raise ValueError(f"{self.name}: no camera named {camera!r}; its cameras are -1 (free), {listed}.")

    @property
    @abc.abstractmethod
    def frame_rate(self) -> float:
        """Agent steps per second of simulated time (the video frame rate)."""

    @abc.abstractmethod
    def rng_state(self) -> dict:
        """The task's random state (tensors and plain values), for exact resumption."""

    @abc.abstractmethod
    def set_rng_state(self, state: dict) -> None:
        """Restores `rng_state()`; the next reset() continues as the saved environment's would."""

    # --- dm_env.Environment ---------------------------------------------------------

    def reset(self) -> dm_env.TimeStep:
        self._needs_reset = False
        self._episode_steps = 0
        obs = self._reset_task()
        _check_finite(self.name, "observation", obs, 0)
        _check_shape(self.name, obs, self._observation_size, 0)
        return dm_env.restart(obs)

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        action = self._to_task_units(action)
        reward = 0.0
        terminated = truncated = False
        for _ in range(self._action_repeat):
            obs, r, terminated, truncated = self._step_task(action)
            reward += r
            if terminated or truncated:
                break
        self._episode_steps += 1
        if self._time_limit is not None and self._episode_steps >= self._time_limit:
            truncated = True
        reward = np.float32(reward)
        _check_finite(self.name, "reward", reward, self._episode_steps)
        _check_finite(self.name, "observation", obs, self._episode_steps)
        _check_shape(self.name, obs, self._observation_size, self._episode_steps)
        if terminated:
            self._needs_reset = True
            return dm_env.TimeStep(_LAST, reward, _ZERO, obs)
        if truncated:
            self._needs_reset = True
            return dm_env.TimeStep(_LAST, reward, _ONE, obs)
        return dm_env.TimeStep(_MID, reward, _ONE, obs)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The task's own action bounds `(low, high)`, which actions in [-1, 1] are rescaled to."""
        return self._action_offset - self._action_scale, self._action_offset + self._action_scale

    def _to_task_units(self, action) -> np.ndarray:
        action = np.asarray(action)
        if action.shape != self._action_shape:
            raise ValueError(
                f"{self.name}: action has shape {action.shape}, expected {self._act_spec.shape} "
                f"(one value in [-1, 1] per actuator)."
            )
        # The cheapest check for a handful of numbers; a NaN fails it too.
        if not all(-1.0 <= x <= 1.0 for x in action.tolist()):
            if not np.isfinite(action).all():
                raise ValueError(f"{self.name}: action contains NaN or inf: {action}.")
            # Values outside [-1, 1] (e.g. tanh round-off) are clipped, as the bounds say.
            action = np.clip(action, -1.0, 1.0)
        if self._unit_bounds:
            return action
        return action * self._action_scale + self._action_offset

    def observation_spec(self) -> specs.Array:
        return self._obs_spec

    def action_spec(self) -> specs.BoundedArray:
        return self._act_spec

    def reward_spec(self) -> specs.Array:
        return self._reward_spec

    def discount_spec(self) -> specs.BoundedArray:
        return self._discount_spec
