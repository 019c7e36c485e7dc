"""Trains on `dmc:walker-walk`: `python launch/run.py --config=configs/walker.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="dmc:walker-walk", name="walker", variant=variant)
    return config
