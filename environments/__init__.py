"""Tasks as `dm_env.Environment`s: one entry point for dm_control and Gymnasium.

    env = environments.make("dmc:walker-walk", seed=0)
    env = environments.make("gym:Hopper-v5", seed=0, action_repeat=2)

Every environment made here returns one flat float32 observation vector, takes
actions in [-1, 1] and has specs that validate every value it returns.
"""

from environments import rendering

rendering.select_backend()  # Before anything imports mujoco: the user's MUJOCO_GL wins.

from environments.base import NonFiniteStep  # noqa: E402
from environments.registry import list_names, make, parse_name  # noqa: E402

__all__ = ["NonFiniteStep", "list_names", "make", "parse_name"]
