"""What a sweep is made of: the grid of cells (`grid`) and one cell on a Ray worker (`cell`).

`launch/sweep.py` drives them.
"""
