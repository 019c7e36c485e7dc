"""Trains on `dmc:cheetah-run`: `python launch/run.py --config=configs/cheetah.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="dmc:cheetah-run", name="cheetah", agent=agent)
    return config
