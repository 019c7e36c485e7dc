"""The paper's own claim at a budget a 2-core CPU can pay: SSPG against SAC on Gymnasium MuJoCo v5, 100k steps.

    python launch/sweep.py --sweep=sweeps/gym100k.py --dir=benchmarks/results/gym100k

The protocol of `sweeps/gym300k.py` at 100k steps, so it tests the claim early in training only: the paper's six
tasks (`PAPER_TASKS`) and HalfCheetah outside the claim; arms `sspg` and `sac` as shipped (alpha learned toward
-|A|), `sspg-fixed` and `sac-fixed` (alpha fixed at 0.2: the paper's and the authors' setting, on Humanoid too,
where the authors use 0.1); seeds 0-4 trained as one group a cell, float32; deterministic evaluation (`tanh(mu)`,
10 episodes) every 10k steps on a separate environment, training-episode returns in train.csv beside it. The
protocol is the paper's Algorithm 1 (updates through the random phase), pinned since the default moved to the
field's. Reacher, Swimmer and Humanoid joined after the first four tasks, and `sac-fixed` last, the protocol
unchanged.

Run two cells at a time at one thread each (`--threads=1 --max_concurrent=2`), and a Humanoid-v5 cell alone on both
cores (`--threads=2 --max_concurrent=1`; `benchmarks/results/cell_layout_humanoid.txt` chose that). A partial cell
resumes from its checkpoint on a machine that kept it. What the cells cost is their `cell.json`, tabled on the page.
"""

from ml_collections import config_dict

FIXED_ALPHA = {"agent": {"tune_alpha": False, "alpha": 0.2}}  # The authors' temperature (main.py --alpha).
# The paper's claim's six (its Figure 1); HalfCheetah-v5 is in its Table 1 only, outside the claim.
PAPER_TASKS = ("gym:Ant-v5", "gym:Hopper-v5", "gym:Reacher-v5", "gym:Swimmer-v5", "gym:Walker2d-v5", "gym:Humanoid-v5")


# The study's reading (eval/results/reading.py); its page says when it was declared relative to its cells.
READING = {
    "metric": "each seed's deterministic evaluation return at the budget (10 episodes of tanh(mu))",
    "budget": 100_000,
    "margin": 0.1,
    "normalisers": (
        "a task's margin is 0.10 of the baseline's progress over the uniform-random policy at the budget (its"
        " mean less the mean return of every random-phase episode of every cell on the task); no published "
        "figure"
    ),
    "aggregate": (
        "the mean over tasks of each difference divided by the baseline's progress there, equal weights, with"
        " a delta-method Welch t interval; margin 0.10"
    ),
    "claim": (
        "per task: ahead (low > 0), comparable (low > -m), behind (high < -m), undecided otherwise, on a 95% "
        "Welch t interval; over the paper's six: holds where every task is ahead or comparable, fails where "
        "Holm's step-down over the six one-sided tests of 'behind' rejects one at 2.5%, not shown otherwise"
    ),
}


def get_config():
    sweep = config_dict.ConfigDict()  # Tuples, so `--sweep.seeds="(0, 1, 2)"` overrides them.
    sweep.base = "configs/walker2d.py"  # Every Gym config is base.make with its env: the cells set theirs.
    sweep.envs = (
        "gym:Hopper-v5",
        "gym:Walker2d-v5",
        "gym:HalfCheetah-v5",
        "gym:Ant-v5",
        # The paper's Figure 1 has these three too (its claim's six with Ant, Hopper, Walker2d): the same
        # protocol, grown by three tasks; HalfCheetah stays, outside the claim.
        "gym:Reacher-v5",
        "gym:Swimmer-v5",
        "gym:Humanoid-v5",
    )
    # `sac-fixed` joined last: the paper's pair at one temperature rule (`sspg-fixed - sac-fixed`).
    sweep.agents = ("sspg", "sspg-fixed", "sac", "sac-fixed")
    sweep.arms = {
        "sspg-fixed": {"config": "sspg", "overrides": FIXED_ALPHA},
        "sac-fixed": {"config": "sac", "overrides": FIXED_ALPHA},
    }
    sweep.seeds = (0, 1, 2, 3, 4)
    sweep.seeds_per_cell = 5
    sweep.overrides = {
        "num_steps": 100_000,
        "eval_every": 10_000,
        "eval_episodes": 10,
        "checkpoint_every": 10_000,
        "precision": "float32",
        # The protocol these cells ran: updates from the first batch on, through the random phase (Algorithm 1),
        # pinned when the default moved to none before `start_steps` ends, so this study stays one study.
        "agent": {"min_replay": 256},
    }
    return sweep
