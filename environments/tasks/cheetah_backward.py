"""Cheetah that must run backwards: an example of a project-defined dm_control task.

Reachable as `dmc:cheetah-run_backward`. Written the way dm_control's suite writes
its domains: a `Physics` with named accessors, a `base.Task` with
`initialize_episode`, `get_observation` and `get_reward`, and a factory
registered in `SUITE`.
"""

import collections

from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base, common
from dm_control.utils import containers, rewards

DOMAIN = "cheetah"
SUITE = containers.TaggedTasks()

_DEFAULT_TIME_LIMIT = 10  # seconds: 1000 control steps, as the suite's cheetah-run.
_RUN_SPEED = 10  # m/s backwards for full reward.


def get_model_and_assets():
    """The suite's cheetah model: this task changes the goal, not the body."""
    return common.read_model("cheetah.xml"), common.ASSETS


@SUITE.add("custom")
def run_backward(time_limit=_DEFAULT_TIME_LIMIT, random=None, environment_kwargs=None):
    """Returns the run-backward task."""
    physics = Physics.from_xml_string(*get_model_and_assets())
    task = CheetahBackward(random=random)
    return control.Environment(physics, task, time_limit=time_limit, **(environment_kwargs or {}))


class Physics(mujoco.Physics):
    """Cheetah physics with the accessors the task needs."""

    def forward_speed(self) -> float:
        """Horizontal speed of the torso's subtree (positive is forwards)."""
        return self.named.data.sensordata["torso_subtreelinvel"][0]


class CheetahBackward(base.Task):
    """Rewards running in the negative x direction at `_RUN_SPEED` or faster."""

    def initialize_episode(self, physics):
        # The indexing assumes one DOF per joint, as in the suite's cheetah.
        limited = physics.model.jnt_limited == 1
        lower, upper = physics.model.jnt_range[limited].T
        physics.data.qpos[limited] = self.random.uniform(lower, upper)
        physics.step(nstep=200)  # Settle on the ground before the episode starts.
        physics.data.time = 0
        super().initialize_episode(physics)

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["position"] = physics.data.qpos[1:].copy()  # Horizontal position left out.
        obs["velocity"] = physics.velocity()
        return obs

    def get_reward(self, physics):
        return rewards.tolerance(
            -physics.forward_speed(),
            bounds=(_RUN_SPEED, float("inf")),
            margin=_RUN_SPEED,
            value_at_margin=0,
            sigmoid="linear",
        )
