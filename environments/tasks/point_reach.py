"""A point mass that must reach a random target: an example task with its own MJCF model.

Reachable as `dmc:point_reach-easy`. The model is `point_reach.xml` beside this file.
"""

import collections
import os

import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards

DOMAIN = "point_reach"
SUITE = containers.TaggedTasks()

_DEFAULT_TIME_LIMIT = 10  # seconds: 500 control steps of 0.02 s.
_XML = os.path.join(os.path.dirname(__file__), "point_reach.xml")


def get_model_and_assets():
    """The model XML string and its assets (none: the textures are built in)."""
    with open(_XML) as f:
        return f.read(), {}


@SUITE.add("custom")
def easy(time_limit=_DEFAULT_TIME_LIMIT, random=None, environment_kwargs=None):
    """Returns the easy reach task: a target radius of 5 cm."""
    physics = Physics.from_xml_string(*get_model_and_assets())
    task = PointReach(target_radius=0.05, random=random)
    return control.Environment(physics, task, time_limit=time_limit, **(environment_kwargs or {}))


class Physics(mujoco.Physics):
    """Point-mass physics with the accessors the task needs."""

    def point_to_target(self) -> np.ndarray:
        """The (x, y) vector from the point mass to the target."""
        return self.named.model.geom_pos["target", :2] - self.named.data.geom_xpos["point", :2]

    def distance(self) -> float:
        return float(np.linalg.norm(self.point_to_target()))


class PointReach(base.Task):
    """Rewards being within `target_radius` of the target, smoothly outside it."""

    def __init__(self, target_radius: float, random=None):
        self._radius = target_radius
        super().__init__(random=random)

    def initialize_episode(self, physics):
        physics.named.model.geom_pos["target", :2] = self.random.uniform(-0.25, 0.25, 2)
        physics.named.data.qpos[["x", "y"]] = self.random.uniform(-0.25, 0.25, 2)
        super().initialize_episode(physics)

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["position"] = physics.position()
        obs["to_target"] = physics.point_to_target()
        obs["velocity"] = physics.velocity()
        return obs

    def get_reward(self, physics):
        return rewards.tolerance(physics.distance(), bounds=(0, self._radius), margin=0.2)
