"""Trains on `gym:Ant-v5`: `python launch/run.py --config=configs/ant.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="gym:Ant-v5", name="ant", agent=agent)
    return config
