"""Trains on `dmc:cheetah-run`: `python launch/run.py --config=configs/cheetah.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="dmc:cheetah-run", name="cheetah", variant=variant)
    return config
