"""A trained policy in your own code: `load_policy(path)` maps the task's own observations to its own actions.

    from eval.policy import load_policy

    policy = load_policy("runs/first")          # a workdir, a group's seed folder, or a checkpoint file
    env = gymnasium.make("Hopper-v5")           # or dm_control's suite.load("walker", "walk")
    obs, _ = env.reset(seed=policy.evaluation_seed)
    action = policy(obs)                        # in env.action_space's bounds; policy.batch(obs [N, D]) -> [N, A]

It acts as the run's evaluations do: deterministically, `tanh(mu)` (TD3: `tanh(f(s))`), rescaled from [-1, 1]
to the task's action bounds. The evaluations ran on an environment seeded `seed + 10000` (`evaluation_seed`),
reset once with that seed and then reset without one, so its episodes continue across evaluations: the first
evaluation's `eval_episodes` episodes are that environment's first ones, the second's the next ones, and so on.
An observation is the task's own: dm_control's `TimeStep.observation` dict (its entries flattened in the task's
order) or Gymnasium's array. The task is resolved from the saved config by the same import-path rules as every
entry point, so a config naming code inside a foreign workdir is refused before anything is imported.
"""

from __future__ import annotations

import dataclasses

import numpy as np

EVALUATION_SEED_OFFSET = 10_000  # The evaluation environment's seed is the run's seed plus this.


class PolicyError(ValueError):
    """A path that holds no policy to load, in one line naming it and the fix."""


@dataclasses.dataclass
class TrainedPolicy:
    """One seed's deterministic policy, in the units of its task's own environment."""

    env: str  # The task, as the run named it.
    seed: int
    time_limit: int | None  # The run's own episode limit in agent steps; None: the task's.
    action_repeat: int
    _policy: object
    _flatten: object
    _scale: np.ndarray
    _offset: np.ndarray

    @property
    def evaluation_seed(self) -> int:
        """The seed of the environment the run's evaluations ran on."""
        return self.seed + EVALUATION_SEED_OFFSET

    def __call__(self, observation) -> np.ndarray:
        """The action for one observation of the task's own environment, in its bounds."""
        return self.batch(self._flatten(observation)[None])[0]

    def batch(self, observations) -> np.ndarray:
        """Actions `[N, A]` for flat observations `[N, D]` (a Gymnasium vector environment's, say)."""
        import torch

        obs = np.asarray(observations, np.float32)
        if obs.ndim != 2:
            raise PolicyError(f"policy.batch takes observations [N, D], got shape {obs.shape}.")
        with torch.inference_mode():
            x = torch.from_numpy(obs)[None]  # The seed axis: one seed's policy, K = 1.
            if hasattr(self._policy, "distribution"):
                unit = torch.tanh(self._policy.distribution(x)[0])[0]
            else:
                unit = self._policy(x)[0]
        return unit.numpy().astype(np.float64) * self._scale + self._offset


def load_policy(path: str, device: str = "cpu") -> TrainedPolicy:
    """The deterministic policy saved at `path`: a run's workdir, a seed folder of a group, or a checkpoint.

    Raises:
      PolicyError: `path` holds no checkpoint, holds a group (name one of its seed folders), or its saved task
        cannot be made (an untrusted or missing import path, in one line).
    """
    import environments
    from agents import evaluation_actor, registry
    from launch.training import checkpoints

    try:
        state = checkpoints.load(path)
    except checkpoints.CheckpointError as error:
        raise PolicyError(str(error)) from None
    saved = checkpoints.saved_config(state)
    if state.get("seed_index") is None:
        raise PolicyError(f"{path} holds a group of {len(saved['seeds'])} seeds: load one of its seed<k> folders.")
    seed = int(saved["seeds"][state["seed_index"]]) if saved.get("seeds") else int(saved["seed"])
    try:
        env = environments.make(
            saved["env"], seed, action_repeat=saved.get("action_repeat", 1), time_limit=saved.get("time_limit")
        )
    except (ValueError, ImportError) as error:
        raise PolicyError(f"{path}: its task cannot be made: {error}") from None
    try:
        actor = evaluation_actor(
            registry.resolve(saved["agent"]), env, checkpoints.saved_agent(state), device, state["seed_index"]
        )
        low, high = env.action_bounds()
        flatten = _flattener(env)
    finally:
        env.close()
    return TrainedPolicy(
        saved["env"],
        seed,
        saved.get("time_limit"),
        saved.get("action_repeat", 1),
        actor.policy,
        flatten,
        (high - low) / 2.0,
        (high + low) / 2.0,
    )


def _flattener(env):
    """Observation of the task's own environment -> the flat float32 vector the policy was trained on."""
    keys = getattr(env, "observation_keys", None)
    if keys is None:
        return lambda observation: np.asarray(observation, np.float32).ravel()
    keys = tuple(keys)

    def flatten(observation) -> np.ndarray:
        if not hasattr(observation, "keys"):
            return np.asarray(observation, np.float32).ravel()  # Already flat, as the project's adapter gives it.
        return np.concatenate([np.asarray(observation[k], np.float32).ravel() for k in keys])

    return flatten
