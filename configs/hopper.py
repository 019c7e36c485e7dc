"""Trains on `gym:Hopper-v5`: `python launch/run.py --config=configs/hopper.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="gym:Hopper-v5", name="hopper", agent=agent)
    return config
