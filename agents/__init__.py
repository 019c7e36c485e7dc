"""SSPG and SAC agents from actor, learner and adder components.

agent = agents.make_agent({"name": "sspg"}, env, seed=0)
agents.EnvironmentLoop(env, agent).run(num_steps=100_000)
"""

from agents.builder import AGENTS, default_config, make_agent, make_config
from agents.loop import EnvironmentLoop, evaluate

__all__ = ["AGENTS", "EnvironmentLoop", "default_config", "evaluate", "make_agent", "make_config"]
