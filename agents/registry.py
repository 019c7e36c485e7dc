"""The agents by name: a built-in one is a folder under `agents/` and one line in `AGENTS`; one from outside the
repository is named by its import path, `agent.name="my_pkg.droq:DroQConfig"`, as Gymnasium's `entry_point`.

An entry maps `agent.name` to its config class as `module:Class`; the config class
names its learner the same way (`LEARNER`), imported only when an agent is built,
so reading and checking a config needs no torch. An import path names the config class
itself (its `LEARNER` names the learner), or a learner class whose `CONFIG` is its config
class; the path is the agent's name in the saved config, so every process (a resume, a
render, a sweep's cells) resolves it from the config alone, given the same `PYTHONPATH`.
"""

from __future__ import annotations

import importlib
from typing import Any

import import_paths
from agents.config import AgentConfig, AgentConfigError

AGENTS: dict[str, str] = {
    "sspg": "agents.sspg.config:SSPGConfig",
    "sac": "agents.sac.config:SACConfig",
    "td3": "agents.td3.config:TD3Config",
}
DEFAULT = "sspg"  # The agent a config trains when it names none (a config file's variant, `agent.name`).


_FROM_PATHS: dict[str, type[AgentConfig]] = {}  # Import path -> config class, for each agent named so.
_LEARNERS: dict[type, type] = {}  # Config class -> learner class, where a path named the learner itself.


def _load(reference: str):
    module, _, name = reference.partition(":")
    return getattr(importlib.import_module(module), name)


def is_path(name) -> bool:
    """Whether `name` is an import path (`module:Attribute`) rather than a built-in agent's name."""
    return import_paths.is_import_path(name) and name not in AGENTS


def _from_path(path: str) -> type[AgentConfig]:
    if path not in _FROM_PATHS:
        try:
            found = import_paths.resolve(path, "agent.name")
        except ImportError as error:
            raise AgentConfigError(str(error)) from None
        cls = found if isinstance(found, type) and issubclass(found, AgentConfig) else getattr(found, "CONFIG", None)
        if not (isinstance(cls, type) and issubclass(cls, AgentConfig)):
            raise AgentConfigError(
                f"agent.name {path!r} is neither an AgentConfig subclass nor a learner class with a CONFIG "
                "(its config class): see WORKSPACE.md, 'Add code from outside'."
            )
        if cls is not found:
            _LEARNERS[cls] = found
        elif not cls.LEARNER:
            raise AgentConfigError(f"agent.name {path!r}: {cls.__name__}.LEARNER names no learner ('module:Class').")
        _FROM_PATHS[path] = cls
    return _FROM_PATHS[path]


def config_class(name: str) -> type[AgentConfig]:
    """The config class registered as `name`, or named by the import path `name`.

    Raises:
      AgentConfigError: no agent of that name, or a path that cannot be imported (one line naming it).
    """
    if is_path(name):
        return _from_path(name)
    if name not in AGENTS:
        raise AgentConfigError(
            f"Unknown agent.name {name!r}: expected one of {', '.join(AGENTS)}, or an import path "
            "('my_pkg.agent:MyConfig') of an agent from outside the repository."
        )
    return _load(AGENTS[name])


def names() -> list[str]:
    """Every agent's name: the built-in ones, then the import paths named so far in this process."""
    return [*AGENTS, *_FROM_PATHS]


def name_of(config: AgentConfig) -> str:
    """The registered name (or import path) of `config`'s class."""
    return next(name for name in names() if type(config) is config_class(name))


def learner_class(config: AgentConfig) -> type:
    """The learner class `config` names, imported now.

    Raises:
      AgentConfigError: it is not a class, or a class that cannot be built (an abstract `update`), naming the fix.
    """
    import inspect

    found = _LEARNERS.get(type(config)) or _load(type(config).LEARNER)
    where = type(config).LEARNER
    if not inspect.isclass(found):
        raise AgentConfigError(
            f"the learner {where} is not a class: LEARNER names a Learner subclass (docs/learner.md)."
        )
    if inspect.isabstract(found):
        missing = ", ".join(sorted(found.__abstractmethods__))
        raise AgentConfigError(
            f"the learner {where} has no {missing}: a learner writes `update(self, batch)` from the steps of "
            "agents/learning.py (docs/learner.md has the contract and a worked example)."
        )
    return found


def presets() -> dict[str, dict[str, Any]]:
    """Every agent's own presets (its config class's `PRESETS`) as dotted config fields, `agent.name` included."""
    found: dict[str, dict[str, Any]] = {}
    for name in names():
        for preset, fields in config_class(name).PRESETS.items():
            found[preset] = {"agent.name": name, **{f"agent.{field}": value for field, value in fields.items()}}
    return found


def all_fields() -> dict[str, type]:
    """Every registered agent's fields and their types (the agent sub-config of a config file)."""
    fields: dict[str, type] = {}
    for name in names():
        fields.update(config_class(name).field_types())
    return fields


def resolve(values: dict[str, Any]) -> AgentConfig:
    """The typed config of agent `values["name"]`; fields left None take that agent's defaults.

    Raises:
      AgentConfigError: an unknown agent, a field the chosen agent does not have (naming
        the agents that do), or a value out of range.
    """
    values = dict(values)
    name = values.pop("name", None)
    cls = config_class(name)
    own = cls.field_types()
    foreign = sorted(k for k, v in values.items() if k not in own and v is not None)
    if foreign:
        owners = [n for n in names() if foreign[0] in config_class(n).field_types()]
        where = f"a field of {', '.join(owners)}" if owners else "no agent's field"
        raise AgentConfigError(f"agent.{foreign[0]} is {where}; agent.name={name!r} has no such field.")
    return cls.from_dict({k: v for k, v in values.items() if k in own})


def to_dict(config: AgentConfig) -> dict[str, Any]:
    """`{"name": ..., **fields}`: the resolved agent sub-config as saved in `config.json`."""
    return {"name": name_of(config), **config.to_dict()}
