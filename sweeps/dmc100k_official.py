"""The authors' exact SSPG (`:official`) beside the DMC-100k grid, on two of its tasks, 5 seeds.

    python launch/sweep.py --sweep=sweeps/dmc100k_official.py --dir=benchmarks/results/dmc100k_official

Same protocol as `sweeps/dmc100k.py` (100k steps, 10 deterministic episodes every 10k).
"""

from ml_collections import config_dict


def get_config():
    sweep = config_dict.ConfigDict()  # Tuples, so `--sweep.seeds="(0, 1, 2)"` overrides them.
    sweep.base = "configs/walker.py"
    sweep.envs = ("dmc:cartpole-swingup", "dmc:walker-walk")
    sweep.agents = ("official",)
    sweep.seeds = (0, 1, 2, 3, 4)
    # The 5 seeds as one process, in float32 as the authors' code (a group reproduces its single runs).
    sweep.seeds_per_cell = 5
    sweep.overrides = {"num_steps": 100_000, "eval_every": 10_000, "eval_episodes": 10, "checkpoint_every": 10_000}
    return sweep
