"""The defaults' claim under the field's protocol: SSPG against SAC on the paper's six Gymnasium v5 tasks, 100k steps,
no update before the 10k uniform-random steps end (the shipped default since the SAC parity study).

    python launch/sweep.py --sweep=sweeps/gym100k_field.py --dir=benchmarks/results/gym100k_field

Everything else is `sweeps/gym100k.py`'s: 5 seeds a cell trained as one group, float32, deterministic evaluation
(`tanh(mu)`, 10 episodes) every 10k steps. Arms `sspg` and `sac`, alpha learned as shipped. Seeds 5-9: the SAC
parity study's `sac-no-warmup-updates` ran seeds 0-4 with this study's `sac` config (`tests/test_committed_cells.py`
compares them field for field), so its Hopper-v5 and Walker2d-v5 `sac` cells replicate that finding rather than
repeat it. Run two cells at a time at one thread each, Humanoid-v5 alone with `--threads=2 --max_concurrent=1`.
"""

from sweeps import gym100k

# The study's reading (eval/results/reading.py), committed before its first cell.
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
    sweep = gym100k.get_config()
    sweep.envs = gym100k.PAPER_TASKS
    sweep.agents = ("sspg", "sac")
    sweep.arms = {}
    sweep.seeds = (5, 6, 7, 8, 9)
    del sweep.overrides["agent"]  # The shipped default: learning starts when the random phase ends.
    return sweep
