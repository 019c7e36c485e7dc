"""Soft Stochastic Policy Gradient (paper section 5)."""

from agents.sspg.learner import SSPGConfig, SSPGLearner

__all__ = ["SSPGConfig", "SSPGLearner"]
