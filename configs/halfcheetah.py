"""Trains on `gym:HalfCheetah-v5`: `python launch/run.py --config=configs/halfcheetah.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="gym:HalfCheetah-v5", name="halfcheetah", variant=variant)
    return config
