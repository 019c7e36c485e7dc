"""Trains on `dmc:walker-walk`: `python launch/run.py --config=configs/walker.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="dmc:walker-walk", name="walker", agent=agent)
    return config
