"""Gymnasium environments with continuous (Box) actions as TaskEnvironments.

`terminated` ends the episode with discount 0, `truncated` (the time limit) with
discount 1, both together with discount 0. The first reset uses the seed; later
resets continue the environment's own generator, so a seed fixes every episode.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import warnings

import numpy as np

from environments.base import TaskEnvironment


@functools.cache
def registered_ids() -> frozenset[str]:
    """Every id in Gymnasium's registry (continuous or not)."""
    import gymnasium

    return frozenset(gymnasium.registry)


def retired(env_id: str) -> bool:
    """Whether `env_id` is one of Gymnasium's retired MuJoCo versions (v2/v3, which need mujoco-py)."""
    import gymnasium

    spec = gymnasium.registry.get(env_id)
    return spec is not None and getattr(spec.entry_point, "__name__", "") == "_raise_mujoco_py_error"


def newest_id(env_id: str) -> str | None:
    """The newest registered version of `env_id`'s task that is not retired (`Hopper-v3` -> `Hopper-v5`)."""
    import gymnasium

    name = env_id.rsplit("-v", 1)[0]
    versions = [
        (spec.version, i)
        for i, spec in gymnasium.registry.items()
        if spec.name == name and spec.namespace is None and spec.version is not None and not retired(i)
    ]
    return max(versions)[1] if versions else None


@functools.cache
def listed_ids() -> tuple[str, ...]:
    """Every task this codebase can train here, in its newest version: what `--list` shows.

    That is each Gymnasium task with bounded continuous (Box) actions and a vector observation
    that can be made on this machine: MuJoCo's and classic control's (Pendulum,
    MountainCarContinuous), and Box2D's where `gymnasium[box2d]` is installed. Each candidate is
    made once to read its spaces (about a second for all of them).
    """
    import gymnasium

    newest: dict[str, tuple[int, str]] = {}
    for env_id, spec in gymnasium.registry.items():
        if spec.version is None or spec.namespace is not None or retired(env_id):
            continue  # Unversioned, a namespace's functional (JAX) versions, or mujoco-py's.
        if spec.version >= newest.get(spec.name, (-1, ""))[0]:
            newest[spec.name] = (spec.version, env_id)
    return tuple(sorted(env_id for _, env_id in newest.values() if _trainable(env_id)))


@contextlib.contextmanager
def _quiet_stderr():
    """Sends file descriptor 2 to /dev/null: MuJoCo's compiler prints its warnings there from C."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _trainable(env_id: str) -> bool:
    """Whether `env_id` can be made here and has bounded Box actions and a vector observation."""
    import gymnasium

    try:
        with warnings.catch_warnings(), _quiet_stderr():  # A model's deprecation notes are not the listing's.
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id)
    except Exception:  # noqa: BLE001 - a dependency this machine lacks (Box2D, a shim): not listed.
        return False
    try:
        actions, observations = env.action_space, env.observation_space
        return (
            isinstance(actions, gymnasium.spaces.Box)
            and bool(np.isfinite(actions.low).all() and np.isfinite(actions.high).all())
            and isinstance(observations, gymnasium.spaces.Box)
            and len(observations.shape) == 1
        )
    finally:
        env.close()


MAX_FRAME_SIZE = 4096  # Pixels per side; the off-screen buffer is grown to the frame up to this.


def _resized(frame: np.ndarray, height: int, width: int) -> np.ndarray:
    """`frame` at `(height, width)` by nearest neighbour (a video's frames must all be one size)."""
    if frame.shape[:2] == (height, width):
        return frame
    rows = np.linspace(0, frame.shape[0] - 1, height).round().astype(np.intp)
    cols = np.linspace(0, frame.shape[1] - 1, width).round().astype(np.intp)
    return np.ascontiguousarray(frame[rows][:, cols])


class GymEnvironment(TaskEnvironment):
    """A Gymnasium environment behind the project's dm_env contract."""

    def __init__(
        self, env_id: str, seed: int, *, action_repeat: int = 1, time_limit: int | None = None, name: str | None = None
    ):
        import gymnasium

        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # Classic control draws with pygame: off-screen.

        kwargs = {}
        if time_limit is not None:
            kwargs["max_episode_steps"] = time_limit * action_repeat
        try:
            env = gymnasium.make(env_id, render_mode="rgb_array", **kwargs)
        except TypeError:  # An environment without rgb_array rendering.
            try:
                env = gymnasium.make(env_id, **kwargs)
            except TypeError as error:
                if name is None:
                    raise
                reason = str(error).split(" was raised from")[0]
                raise ValueError(
                    f"env {name!r} cannot be made with no arguments ({reason}): name a function that makes it with "
                    f"them instead, e.g. def make(render_mode=None): return {name.rpartition(':')[2]}(..., "
                    "render_mode=render_mode) (WORKSPACE.md, 'Add code from outside')."
                ) from None
        _check_observations(env, name or f"gym:{env_id}")
        space = env.action_space
        if not isinstance(space, gymnasium.spaces.Box):
            env.close()
            raise ValueError(
                f"gym:{env_id} has {type(space).__name__} actions; SSPG and SAC need "
                "continuous (Box) actions, e.g. gym:Hopper-v5 or gym:Pendulum-v1."
            )
        if not (np.isfinite(space.low).all() and np.isfinite(space.high).all()):
            env.close()
            raise ValueError(f"gym:{env_id} has unbounded actions; the [-1, 1] rescaling needs finite bounds.")
        self._env = env
        self._dtype = space.dtype
        self._seed = seed
        self._seeded = False
        self._renderers: dict = {}
        size = int(np.prod(env.observation_space.shape))
        super().__init__(
            name or f"gym:{env_id}", size, space.low, space.high, action_repeat=action_repeat, time_limit=time_limit
        )

    def _own_limit(self) -> int | None:
        spec = self._env.spec
        return None if spec is None or spec.max_episode_steps is None else int(spec.max_episode_steps)

    @property
    def gym_env(self):
        """The wrapped Gymnasium environment, for benchmarks and inspection."""
        return self._env

    def _reset_task(self) -> np.ndarray:
        if self._seeded:
            obs, _ = self._env.reset()
        else:
            obs, _ = self._env.reset(seed=self._seed)
            self._seeded = True
        return np.asarray(obs, np.float32).ravel()

    def _step_task(self, action):
        obs, reward, terminated, truncated, _ = self._env.step(action.astype(self._dtype, copy=False))
        return np.asarray(obs, np.float32).ravel(), float(reward), bool(terminated), bool(truncated)

    def render(self, height: int = 480, width: int = 640, camera: int | str | None = None) -> np.ndarray:
        base = self._env.unwrapped
        if not self._is_mujoco():
            # A task that draws itself (classic control through pygame): its own frame, scaled to the size.
            if camera is not None:
                raise ValueError(f"{self.name} draws itself and has no cameras to choose: leave --camera out.")
            frame = self._env.render()
            if frame is None or getattr(frame, "ndim", 0) != 3:
                raise ValueError(f"{self.name} does not render to an RGB array (render_mode='rgb_array').")
            return _resized(np.asarray(frame, np.uint8), height, width)
        from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

        key = (height, width, camera)
        if key not in self._renderers:
            vis = base.model.vis.global_
            vis.offwidth, vis.offheight = max(vis.offwidth, width), max(vis.offheight, height)
            kwargs = {"camera_name": camera} if isinstance(camera, str) else {"camera_id": camera}
            self._renderers[key] = MujocoRenderer(
                base.model, base.data, base.mujoco_renderer.default_cam_config, width, height, **kwargs
            )
        return self._renderers[key].render("rgb_array")

    def _is_mujoco(self) -> bool:
        base = self._env.unwrapped
        return hasattr(base, "model") and hasattr(base, "mujoco_renderer")

    def _camera_model(self):
        return self._env.unwrapped.model if self._is_mujoco() else None

    def _max_frame_size(self) -> tuple[int, int]:
        return MAX_FRAME_SIZE, MAX_FRAME_SIZE  # `render` grows the model's buffer to the frame.

    @property
    def frame_rate(self) -> float:
        fps = self._env.metadata.get("render_fps")
        if fps is None:
            fps = 1.0 / self._env.unwrapped.dt
        return float(fps) / self._action_repeat

    def rng_state(self) -> dict:
        return {"seeded": self._seeded, "np_random": self._env.unwrapped.np_random.bit_generator.state}

    def set_rng_state(self, state: dict) -> None:
        if state["seeded"]:
            self._env.reset(seed=self._seed)  # Creates the generator; its state is then replaced.
            self._env.unwrapped.np_random.bit_generator.state = state["np_random"]
        self._seeded = bool(state["seeded"])
        self._needs_reset = True

    def close(self):
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._env.close()


def _check_observations(env, name: str) -> None:
    """Refuses an observation space the agents cannot read as one vector, naming the fix (the env is closed)."""
    import gymnasium

    space = env.observation_space
    if not isinstance(space, gymnasium.spaces.Box):
        env.close()
        raise ValueError(
            f"{name} observes a {type(space).__name__} space; the agents read one flat vector (a Box): make it in a "
            "function that returns gymnasium.wrappers.FlattenObservation(env)."
        )
    if space.dtype == np.uint8 and len(space.shape) >= 2:
        env.close()
        raise ValueError(
            f"{name} observes images (uint8 {space.shape}); the agents here learn from states, not pixels: give "
            "it a state observation, or flatten it yourself (FlattenObservation) to train on raw pixels as a vector."
        )
