"""Soft Stochastic Policy Gradient (paper section 5): `config.py`, `losses.py`, `learner.py`."""
