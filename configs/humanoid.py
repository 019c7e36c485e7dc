"""Trains on `dmc:humanoid-run`: `python launch/run.py --config=configs/humanoid.py[:sac]`."""

from configs import base


def get_config(agent: str = "sspg"):
    """The config; the optional parameter picks the agent (`sspg` or `sac`)."""
    agent = agent or "sspg"
    config = base.make(env="dmc:humanoid-run", name="humanoid", agent=agent)
    return config
