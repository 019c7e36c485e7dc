"""Task names, their parsing, and the one `make` entry point for both families.

Names have the form `dmc:<domain>-<task>` (the DeepMind Control Suite and the
project's own tasks in `environments/tasks/`) or `gym:<EnvId>` (Gymnasium
environments with continuous actions), or are an import path to a task outside the
repository, `my_pkg.tasks:walker_backward`, as Gymnasium's `entry_point`: either a
dm_control suite-style factory (`def easy(time_limit=..., random=None,
environment_kwargs=None)`, told by its `random` parameter) or a Gymnasium environment
class or function returning one. The path is the task's name in the saved config, so
every process resolves it from the config alone, given the same `PYTHONPATH`.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import re

import import_paths
from environments.base import TaskEnvironment

FAMILIES = ("dmc", "gym")
PATH = "path"  # The family `parse_name` gives a task named by its import path.
_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")
_LIST_HINT = "Run `python -m environments --list` to see every name."


def parse_name(name: str) -> tuple[str, str]:
    """Splits `family:rest` and checks the form of `rest` for its family.

    Args:
      name: e.g. `dmc:walker-walk` or `gym:Hopper-v5`.

    Returns:
      `(family, rest)`.

    Raises:
      ValueError: the name is not of a form this module knows.
    """
    if not isinstance(name, str) or ":" not in name:
        guess = _close_matches(str(name).replace("_", "-"), list_names())
        hint = f" Did you mean {', '.join(guess)}?" if guess else ""
        raise ValueError(
            f"Task name {name!r} has no family prefix: expected 'dmc:<domain>-<task>' "
            f"(e.g. 'dmc:walker-walk') or 'gym:<EnvId>' (e.g. 'gym:Hopper-v5').{hint} {_LIST_HINT}"
        )
    family, rest = name.split(":", 1)
    if family not in FAMILIES and _IMPORT_PATH.match(name) and ("." in family or _importable(family)):
        return PATH, name  # An import path, as agents and loggers take them: `mytasks:make` too.
    if family not in FAMILIES:
        raise ValueError(
            f"Task name {name!r} has unknown family {family!r}: expected one of "
            f"{', '.join(f + ':' for f in FAMILIES)}. {_LIST_HINT}"
        )
    if family == "dmc" and (rest.count("-") < 1 or rest.startswith("-") or rest.endswith("-")):
        raise ValueError(
            f"Task name {name!r} is not of the form 'dmc:<domain>-<task>' "
            f"(e.g. 'dmc:walker-walk', 'dmc:ball_in_cup-catch'). {_LIST_HINT}"
        )
    if family == "gym" and not rest:
        raise ValueError(f"Task name {name!r} is missing the environment id, e.g. 'gym:Hopper-v5'.")
    return family, rest


def make(
    name: str,
    seed: int = 0,
    *,
    action_repeat: int = 1,
    time_limit: int | None = None,
) -> TaskEnvironment:
    """Builds the named task as a `dm_env.Environment`.

    Args:
      name: `dmc:<domain>-<task>` or `gym:<EnvId>`; see `list_names()`.
      seed: seeds the task's randomness; the same seed gives the same episodes.
      action_repeat: each agent action is applied this many times; rewards are summed.
      time_limit: episode length in agent steps (after action repeat), replacing the
        task's own limit; the episode then ends as LAST with discount 1.

    Returns:
      An environment with a flat float32 observation and actions in [-1, 1].

    Raises:
      ValueError: unknown name, wrong form, discrete actions or bad options.
    """
    family, rest = parse_name(name)
    if not isinstance(action_repeat, int) or action_repeat < 1:
        raise ValueError(f"action_repeat must be an integer >= 1, got {action_repeat!r}.")
    if time_limit is not None and (not isinstance(time_limit, int) or time_limit < 1):
        raise ValueError(f"time_limit must be None or an integer >= 1, got {time_limit!r}.")
    if family == PATH:
        return _from_path(rest, seed, action_repeat, time_limit)
    if family == "dmc":
        from environments import dmc

        domain, task = rest.split("-", 1)
        if (domain, task) not in dmc.all_tasks():
            raise ValueError(_unknown(name, list_names("dmc")))
        return dmc.DMCEnvironment(domain, task, seed, action_repeat=action_repeat, time_limit=time_limit)
    from environments import gym_adapter

    if gym_adapter.retired(rest):
        newest = gym_adapter.newest_id(rest)
        raise ValueError(
            f"gym:{rest} is one of Gymnasium's retired MuJoCo versions: v2/v3 need mujoco-py, which is not "
            f"supported; use {f'gym:{newest}' if newest else 'a -v5 task'} (python -m environments --list)."
        )
    if rest not in gym_adapter.registered_ids():
        offered = [f"gym:{i}" for i in gym_adapter.registered_ids() if not gym_adapter.retired(i)]
        raise ValueError(_unknown(name, offered))
    return gym_adapter.GymEnvironment(rest, seed, action_repeat=action_repeat, time_limit=time_limit)


def _from_path(path: str, seed: int, action_repeat: int, time_limit: int | None) -> TaskEnvironment:
    """The task an import path names: a dm_control suite-style factory, or a Gymnasium environment (its class or a
    function returning one), registered with Gymnasium as `outside/module.Name`."""
    try:
        found = import_paths.resolve(path, "env")
    except ImportError as error:
        raise ValueError(str(error)) from None
    try:
        parameters = inspect.signature(found).parameters
    except (TypeError, ValueError):
        raise ValueError(f"env {path!r} names a {type(found).__name__}, not a task factory or class.") from None
    if _is_dm_control_task(found):
        raise ValueError(
            f"env {path!r} names a dm_control Task class; name a suite-style factory that builds the environment "
            f"from it: def make(time_limit=None, random=None, environment_kwargs=None): return control.Environment("
            f"physics, {path.rpartition(':')[2]}(random=random), time_limit=..., **(environment_kwargs or {{}})) "
            "(WORKSPACE.md, 'Adding a dm_control task')."
        )
    if "random" in parameters:
        from environments import dmc

        takes = {n for n, p in parameters.items() if p.kind is not p.VAR_KEYWORD}
        if not any(p.kind is p.VAR_KEYWORD for p in parameters.values()) and not {"environment_kwargs"} <= takes:
            raise ValueError(
                f"env {path!r}: a suite-style factory takes time_limit, random and environment_kwargs, and this one "
                f"takes ({', '.join(parameters)}): add environment_kwargs=None and pass it to control.Environment "
                "(WORKSPACE.md, 'Adding a dm_control task')."
            )

        return dmc.DMCEnvironment(
            "", "", seed, action_repeat=action_repeat, time_limit=time_limit, factory=found, name=path
        )
    import gymnasium

    from environments import gym_adapter

    env_id = "outside/" + path.replace(":", ".")  # Gymnasium's make would read `module:Name` itself: no colon.
    if env_id not in gymnasium.registry:
        gymnasium.register(id=env_id, entry_point=found)
    return gym_adapter.GymEnvironment(env_id, seed, action_repeat=action_repeat, time_limit=time_limit, name=path)


def _importable(module: str) -> bool:
    """Whether a top-level module of that name can be found (found, not imported: its code runs once resolved)."""
    import importlib.util

    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def _is_dm_control_task(found) -> bool:
    """Whether `found` is a dm_control `Task` class (a task's logic, not a factory of its environment)."""
    if not inspect.isclass(found):
        return False
    try:
        from dm_control.rl import control
    except ImportError:
        return False
    return issubclass(found, control.Task)


@functools.cache
def _dmc_names() -> tuple[str, ...]:
    from environments import dmc

    return tuple(f"dmc:{d}-{t}" for d, t in dmc.all_tasks())


@functools.cache
def _gym_names() -> tuple[str, ...]:
    from environments import gym_adapter

    return tuple(f"gym:{i}" for i in gym_adapter.listed_ids())


def list_names(family: str | None = None) -> list[str]:
    """Every task name `make` accepts (Gymnasium: its MuJoCo tasks), sorted."""
    names: list[str] = []
    if family in (None, "dmc"):
        names += _dmc_names()
    if family in (None, "gym"):
        names += _gym_names()
    return sorted(names)


def _close_matches(name: str, candidates: list[str]) -> list[str]:
    lowered = {c.lower(): c for c in candidates}
    hits = difflib.get_close_matches(name.lower(), list(lowered), n=5, cutoff=0.6)
    return [lowered[h] for h in hits]


def _unknown(name: str, candidates: list[str]) -> str:
    matches = _close_matches(name, candidates)
    hint = f" Close matches: {', '.join(matches)}." if matches else ""
    return f"Unknown task {name!r}.{hint} {_LIST_HINT}"
