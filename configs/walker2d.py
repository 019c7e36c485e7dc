"""Trains on `gym:Walker2d-v5`: `python launch/run.py --config=configs/walker2d.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="gym:Walker2d-v5", name="walker2d", agent=agent)
    return config
