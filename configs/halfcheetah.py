"""Trains on `gym:HalfCheetah-v5`: `python launch/run.py --config=configs/halfcheetah.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="gym:HalfCheetah-v5", name="halfcheetah", agent=agent)
    return config
