"""A seconds-long sweep for tests and a first look.

python launch/sweep.py --sweep=sweeps/smoke.py --dir=/tmp/smoke-sweep
"""

from ml_collections import config_dict


def get_config():
    sweep = config_dict.ConfigDict()  # Tuples, so `--sweep.seeds="(0, 1, 2)"` overrides them.
    sweep.base = "configs/smoke.py"
    sweep.envs = ("dmc:cartpole-swingup", "dmc:point_reach-easy")
    sweep.agents = ("sspg", "sac")
    sweep.seeds = (0, 1)
    sweep.seeds_per_cell = 1  # Seeds trained together in one process (seeds as a batch axis).
    sweep.overrides = {"num_steps": 300, "eval_every": 150, "checkpoint_every": 100}
    return sweep
