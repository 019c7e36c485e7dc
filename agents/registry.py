"""The agents by name: adding one is a folder under `agents/` and one line in `AGENTS`.

An entry maps `agent.name` to its config class as `module:Class`; the config class
names its learner the same way (`LEARNER`), imported only when an agent is built,
so reading and checking a config needs no torch.
"""

from __future__ import annotations

import importlib
from typing import Any

from agents.config import AgentConfig, AgentConfigError

AGENTS: dict[str, str] = {
    "sspg": "agents.sspg.config:SSPGConfig",
    "sac": "agents.sac.config:SACConfig",
    "td3": "agents.td3.config:TD3Config",
}
DEFAULT = "sspg"  # The agent a config trains when it names none (a config file's variant, `agent.name`).


def _load(reference: str):
    module, _, name = reference.partition(":")
    return getattr(importlib.import_module(module), name)


def config_class(name: str) -> type[AgentConfig]:
    """The config class registered as `name`.

    Raises:
      AgentConfigError: no agent of that name.
    """
    if name not in AGENTS:
        raise AgentConfigError(f"Unknown agent.name {name!r}: expected one of {', '.join(AGENTS)}.")
    return _load(AGENTS[name])


def name_of(config: AgentConfig) -> str:
    """The registered name of `config`'s class."""
    return next(name for name in AGENTS if type(config) is config_class(name))


def learner_class(config: AgentConfig) -> type:
    """The learner class `config` names, imported now."""
    return _load(type(config).LEARNER)


def presets() -> dict[str, dict[str, Any]]:
    """Every agent's own presets (its config class's `PRESETS`) as dotted config fields, `agent.name` included."""
    found: dict[str, dict[str, Any]] = {}
    for name in AGENTS:
        for preset, fields in config_class(name).PRESETS.items():
            found[preset] = {"agent.name": name, **{f"agent.{field}": value for field, value in fields.items()}}
    return found


def all_fields() -> dict[str, type]:
    """Every registered agent's fields and their types (the agent sub-config of a config file)."""
    fields: dict[str, type] = {}
    for name in AGENTS:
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
        owners = [n for n in AGENTS if foreign[0] in config_class(n).field_types()]
        where = f"a field of {', '.join(owners)}" if owners else "no agent's field"
        raise AgentConfigError(f"agent.{foreign[0]} is {where}; agent.name={name!r} has no such field.")
    return cls.from_dict({k: v for k, v in values.items() if k in own})


def to_dict(config: AgentConfig) -> dict[str, Any]:
    """`{"name": ..., **fields}`: the resolved agent sub-config as saved in `config.json`."""
    return {"name": name_of(config), **config.to_dict()}
