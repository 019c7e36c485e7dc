"""Soft Actor-Critic with a learned temperature (Haarnoja et al. 2018, v2): the baseline.

`config.py`, `losses.py`, `learner.py`, shaped as `agents/sspg/`.
"""
