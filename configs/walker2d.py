"""Trains on `gym:Walker2d-v5`: `python launch/run.py --config=configs/walker2d.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="gym:Walker2d-v5", name="walker2d", variant=variant)
    return config
