"""Trains on `gym:Humanoid-v5`: `python launch/run.py --config=configs/humanoid_gym.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="gym:Humanoid-v5", name="humanoid_gym", agent=agent)
    config.agent.alpha = 0.1 if agent == "sspg" else None  # The authors' Humanoid setting.
    return config
