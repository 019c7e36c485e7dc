"""Evaluation tools: videos of a policy and learning-curve plots."""
