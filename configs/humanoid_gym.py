"""Trains on `gym:Humanoid-v5`: `python launch/run.py --config=configs/humanoid_gym.py[:sac|:official|:paper]`."""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="gym:Humanoid-v5", name="humanoid_gym", variant=variant)
    if config.variant in base.PRESETS:  # The fixed-alpha presets; the default learns its alpha.
        config.agent.alpha = base.HUMANOID_SSPG_ALPHA
    return config
