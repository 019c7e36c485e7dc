"""The state-based DMC-100k benchmark and its temperature study: six tasks, SSPG and SAC each with a
learned and a fixed temperature (the 2x2), 5 seeds, 100k environment steps.

    python launch/sweep.py --sweep=sweeps/dmc100k.py --dir=benchmarks/results/dmc100k

Arms: `sspg` (the default: alpha learned from 1.0 toward -|A| on H(s')), `sspg-fixed` (alpha
fixed at 0.2, the paper's and the authors' setting, which the first round's `sspg` cells ran),
`sac` (alpha learned from 1.0 toward -|A|, as shipped) and `sac-fixed` (SAC with alpha fixed at
0.2). Deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k steps on a separate
environment; each arm's defaults as shipped, no per-task tuning. Each cell is one task x arm with
its 5 seeds trained together, one torch thread per cell and one cell per core: that layout trained
1.37-2.0x the seed-steps per second of one cell on both cores (`benchmarks/results/cell_layout.txt`),
about an hour per cell, two at a time. The cells pin bfloat16, so the sweep runs where the CPU has
bfloat16 matmuls (AMX or AVX-512 BF16; the committed cells ran on a Xeon with AMX) and is refused at
the door elsewhere, rather than add float32 cells to a bfloat16 table.
"""

from ml_collections import config_dict

FIXED_ALPHA = {"agent": {"tune_alpha": False, "alpha": 0.2}}  # The authors' temperature (main.py --alpha).


def get_config():
    sweep = config_dict.ConfigDict()  # Tuples, so `--sweep.seeds="(0, 1, 2)"` overrides them.
    sweep.base = "configs/walker.py"
    sweep.envs = (
        "dmc:finger-spin",
        "dmc:cartpole-swingup",
        "dmc:reacher-easy",
        "dmc:cheetah-run",
        "dmc:walker-walk",
        "dmc:ball_in_cup-catch",
    )
    sweep.agents = ("sspg", "sspg-fixed", "sac", "sac-fixed")
    sweep.arms = {
        "sspg-fixed": {"config": "sspg", "overrides": FIXED_ALPHA},
        "sac-fixed": {"config": "sac", "overrides": FIXED_ALPHA},
    }
    sweep.seeds = (0, 1, 2, 3, 4)
    # The 5 seeds of a cell train as one process in bfloat16: a group reproduces its single runs, and
    # bfloat16 met the learning bars as float32 did (RESULTS.md, "The same bars with bfloat16").
    sweep.seeds_per_cell = 5
    sweep.overrides = {
        "num_steps": 100_000,
        "eval_every": 10_000,
        "eval_episodes": 10,
        "checkpoint_every": 10_000,
        "precision": "bfloat16",
    }
    return sweep
