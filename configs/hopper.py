"""Trains on `gym:Hopper-v5`: `python launch/run.py --config=configs/hopper.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="gym:Hopper-v5", name="hopper", variant=variant)
    return config
