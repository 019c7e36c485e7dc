"""Off-screen rollouts of a policy written as H.264 MP4 at the task's real frame rate."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable

import numpy as np

from agents.core import Actor
from launch.pids import running


def check_writable(path: str) -> None:
    """Fails now, before any rollout, if `path` cannot be written.

    Raises:
      OSError: with the path and the reason.
    """
    directory = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(directory, exist_ok=True)
    except OSError as error:
        raise OSError(f"Cannot create the folder for {path}: {error.strerror}.") from None
    if not os.access(directory, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise OSError(f"Cannot write {path}: permission denied.")
    if os.path.isdir(path):
        raise OSError(f"Cannot write {path}: it is a folder; give a file name ending in .mp4.")


def record(
    env,
    actor: Actor,
    path: str,
    *,
    episodes: int = 1,
    height: int = 480,
    width: int = 640,
    camera=None,
    max_steps: int | None = None,
    stop: Callable[[], bool] | None = None,
) -> list[tuple[float, int]]:
    """Runs `episodes` episodes with `actor`, renders every control step, writes one MP4.

    Args:
      env: a `TaskEnvironment` (it has `render` and `frame_rate`).
      actor: chooses the actions of one seed (a deterministic one for evaluation; see
        `Agent.evaluation_actor(seed_index=...)` for one seed of a group).
      path: the .mp4 to write.
      episodes: episodes to run, one after the other in the same video.
      height, width: frame size in pixels (even numbers, as H.264 needs).
      camera: camera id or name; None for the task's tracking camera.
      max_steps: cut each episode after this many steps.
      stop: asked at every step; once it is true, the render stops with `KeyboardInterrupt` (raised here,
        in the loop: a SIGINT handler that only sets a flag cannot be swallowed by a library's callback,
        as a KeyboardInterrupt raised inside imageio's or MuJoCo's code can be).

    Returns:
      Each episode's `(return, steps)`; the video holds `steps + 1` frames of it (the first
      observation, then one per control step).

    The frames go to a temporary file beside `path` (`.<name>.partial-<pid>.mp4`), renamed to `path` only once
    the video is whole: a render stopped leaves no partial MP4 under the name asked for, and removes its own
    temporary file; one SIGKILLed cannot, so the next video to `path` removes it (its writer's pid gone).
    """
    import imageio.v2 as imageio

    if height % 2 or width % 2:
        raise ValueError(f"Video size must be even for H.264, got {width}x{height}.")
    check_writable(path)
    episodes_done = []
    partial = _partial(path, os.getpid())
    _remove_stale_partials(path)
    writer = imageio.get_writer(
        partial, fps=env.frame_rate, codec="libx264", quality=7, pixelformat="yuv420p", macro_block_size=2
    )
    whole = False
    try:
        for _ in range(episodes):
            timestep = env.reset()
            actor.observe_first(timestep)  # One seed: observations [1, D], actions [1, A].
            writer.append_data(env.render(height, width, camera))
            total, steps = 0.0, 0
            while not timestep.last() and (max_steps is None or steps < max_steps):
                if stop is not None and stop():
                    raise KeyboardInterrupt
                action = actor.select_action(timestep.observation[None])
                timestep = env.step(action[0])
                actor.observe(action, [timestep])
                writer.append_data(np.asarray(env.render(height, width, camera)))
                total += float(timestep.reward)
                steps += 1
            episodes_done.append((total, steps))
        whole = True
    except Exception:
        if stop is not None and stop():  # ffmpeg stopped by the same Ctrl-C (its pipe broke): an interruption.
            raise KeyboardInterrupt from None
        raise
    finally:
        writer.close()
        if whole:
            os.replace(partial, path)
        elif os.path.exists(partial):
            os.remove(partial)
    return episodes_done


def _partial(path: str, pid: int) -> str:
    """The temporary file a video to `path` is written to by process `pid`."""
    return os.path.join(os.path.dirname(os.path.abspath(path)), f".{os.path.basename(path)}.partial-{pid}.mp4")


def _remove_stale_partials(path: str) -> None:
    """Removes the temporary files of earlier videos to `path` whose writer no longer runs (a SIGKILLed render)."""
    import re

    folder, name = os.path.split(_partial(path, 0))
    stem = re.escape(name[: -len("0.mp4")])
    for found in os.listdir(folder) if os.path.isdir(folder) else ():
        match = re.fullmatch(stem + r"(\d+)\.mp4", found)
        if match and int(match.group(1)) != os.getpid() and not running(int(match.group(1))):
            with contextlib.suppress(OSError):
                os.remove(os.path.join(folder, found))
