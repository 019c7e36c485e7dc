"""Trains on `gym:Ant-v5`: `python launch/run.py --config=configs/ant.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="gym:Ant-v5", name="ant", variant=variant)
    return config
