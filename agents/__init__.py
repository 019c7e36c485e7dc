"""Agents from actor, learner and adder components (after Acme).

    agent = agents.make_agent({"name": "sspg"}, env, seed=0)
    agents.EnvironmentLoop(env, agent).run(num_steps=100_000)

The names below are imported on first use, so `agents.registry` and the config
classes load without torch (a config file parses without it).
"""

import importlib

_LAZY = {
    "make_agent": "agents.builder",
    "evaluation_actor": "agents.builder",
    "EnvironmentLoop": "agents.loop",
    "evaluate": "agents.loop",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
