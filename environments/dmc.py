"""DeepMind Control Suite tasks (and the project's own, `environments/tasks/`) as TaskEnvironments.

The observation is dm_control's observation dict concatenated into one float32
vector in the order of the task's `observation_spec()` (the order the task's
`get_observation` builds it in; fixed per task), each entry flattened, scalars
as length-1.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable

import dm_env
import numpy as np

from environments import tasks as custom_tasks
from environments.base import TaskEnvironment

_LAST = dm_env.StepType.LAST


@functools.cache
def all_tasks() -> dict[tuple[str, str], Callable]:
    """`(domain, task) -> factory` for the suite's tasks and the project's own."""
    from dm_control import suite

    table: dict[tuple[str, str], Callable] = {(d, t): functools.partial(_load_suite, d, t) for d, t in suite.ALL_TASKS}
    for key, factory in custom_tasks.registered().items():
        if key in table:
            raise ValueError(
                f"Custom task {key[0]}-{key[1]} in environments/tasks/ has the name of a "
                "dm_control suite task; give it another task name."
            )
        table[key] = factory
    return table


def _load_suite(domain, task, **task_kwargs):
    from dm_control import suite

    env_kwargs = task_kwargs.pop("environment_kwargs", None)
    return suite.load(domain, task, task_kwargs=task_kwargs, environment_kwargs=env_kwargs)


class DMCEnvironment(TaskEnvironment):
    """A dm_control `control.Environment` behind the project's dm_env contract."""

    def __init__(
        self,
        domain: str,
        task: str,
        seed: int,
        *,
        action_repeat: int = 1,
        time_limit: int | None = None,
        factory: Callable | None = None,
        name: str | None = None,
    ):
        """`factory` (a suite-style task factory from outside the repository, named `name`) replaces the lookup of
        `domain` and `task`."""
        task_kwargs = {"random": seed, "environment_kwargs": {"flat_observation": False}}
        if time_limit is not None:
            # The base class counts agent steps; dm_control's own limit must not end first.
            task_kwargs["time_limit"] = float("inf")
        name = name or f"dmc:{domain}-{task}"
        self._env = (factory or all_tasks()[(domain, task)])(**task_kwargs)
        if not callable(getattr(self._env, "observation_spec", None)):
            raise ValueError(
                f"{name} returned {type(self._env).__name__}, not a dm_control environment: a factory returns the "
                "control.Environment it builds (WORKSPACE.md, 'Adding a dm_control task')."
            )
        try:
            observation_spec = self._env.observation_spec()  # dm_control builds it from a first observation.
        except AttributeError as error:
            raise ValueError(
                f"{name}: its task's get_observation must return numpy arrays ({error}); "
                "see WORKSPACE.md, 'Adding a dm_control task'."
            ) from None
        self._keys = tuple(observation_spec.keys())
        self._slices, size = [], 0
        for key, spec in observation_spec.items():
            n = int(np.prod(spec.shape))
            self._slices.append((key, slice(size, size + n), len(spec.shape) > 1))
            size += n
        self._size = size
        spec = self._env.action_spec()
        super().__init__(
            name,
            size,
            spec.minimum,
            spec.maximum,
            action_repeat=action_repeat,
            time_limit=time_limit,
        )

    def _own_limit(self) -> int | None:
        limit = getattr(self._env, "_step_limit", None)  # dm_control's time_limit / control_timestep.
        return None if limit is None or not math.isfinite(limit) else int(limit)

    @property
    def observation_keys(self) -> tuple[str, ...]:
        """The dm_control observation keys, in the order they are concatenated."""
        return self._keys

    @property
    def physics(self):
        return self._env.physics

    @property
    def dm_control_env(self):
        """The wrapped dm_control environment, for benchmarks and inspection."""
        return self._env

    def _flatten(self, observation) -> np.ndarray:
        # Slice assignment into one fresh buffer: the cheapest flatten (this runs every step).
        out = np.empty(self._size, np.float32)
        for key, where, reshape in self._slices:
            value = observation[key]
            out[where] = np.ravel(value) if reshape else value
        return out

    def _reset_task(self) -> np.ndarray:
        return self._flatten(self._env.reset().observation)

    def _step_task(self, action):
        ts = self._env.step(action)
        if ts.step_type is not _LAST:
            return self._flatten(ts.observation), ts.reward, False, False
        terminated = ts.discount == 0.0
        return self._flatten(ts.observation), ts.reward, terminated, not terminated

    def render(self, height: int = 480, width: int = 640, camera: int | str | None = None) -> np.ndarray:
        # Camera 0 is the tracking camera in the suite's models.
        return self._env.physics.render(height=height, width=width, camera_id=0 if camera is None else camera)

    def _camera_model(self):
        return self._env.physics.model.ptr

    @property
    def frame_rate(self) -> float:
        return 1.0 / (self._env.control_timestep() * self._action_repeat)

    def rng_state(self) -> dict:
        name, keys, pos, has_gauss, cached = self._env.task.random.get_state()
        return {
            "name": name,
            "keys": keys.tolist(),  # Plain ints: safe to save, and no torch in this layer.
            "pos": int(pos),
            "has_gauss": int(has_gauss),
            "cached_gaussian": float(cached),
        }

    def set_rng_state(self, state: dict) -> None:
        keys = np.asarray(state["keys"], np.uint32)
        self._env.task.random.set_state(
            (state["name"], keys, state["pos"], state["has_gauss"], state["cached_gaussian"])
        )
        self._needs_reset = True

    def close(self):
        # Its rendering contexts are freed now, while dm_control's render thread still runs: left to the garbage
        # collector at exit (OSMesa), each freeing printed "cannot schedule new futures after shutdown".
        with contextlib.suppress(Exception):  # A physics already freed, or never rendered: nothing to free.
            self._env.physics.free()
        self._env.close()
