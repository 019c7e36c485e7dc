"""Soft Actor-Critic with a learned temperature (Haarnoja et al. 2018, v2): the baseline."""

from agents.sac.learner import SACConfig, SACLearner

__all__ = ["SACConfig", "SACLearner"]
