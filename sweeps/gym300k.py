"""The paper's own claim on its own ground: SSPG against SAC on Gymnasium MuJoCo v5, 5 seeds, 300k steps.

    python launch/sweep.py --sweep=sweeps/gym300k.py --dir=benchmarks/results/gym300k

The paper says SSPG "performs comparably or outperforms SAC in all environments" of Gym MuJoCo (v2, training
returns, five seeds, no intervals). Tasks, arms, seeds, evaluation and precision are `sweeps/gym100k.py`'s: the
paper's six v5 tasks and HalfCheetah outside the claim; `sspg`, `sac` (alpha learned as shipped), `sspg-fixed` and
`sac-fixed` (alpha fixed at 0.2, the paper's and the authors' setting); seeds 0-4 for every arm, no per-task tuning,
deterministic evaluation (`tanh(mu)`, 10 episodes) every 10k steps on a separate environment, train.csv logging each
training episode's return beside it (the paper's metric); the old protocol's updates through the random phase.

Layout: a cell must finish inside one session (a fresh machine keeps no checkpoints), so the seeds go two to a cell,
(0, 1), (2, 3) and (4): 84 cells, one torch thread each, two at a time, in float32. At 100k steps the same protocol
is `sweeps/gym100k.py`, what a 2-core CPU can pay now; this sweep waits for a faster machine (no cell has run).
"""

from sweeps import gym100k

# The study's reading (eval/results/reading.py); its page says when it was declared relative to its cells.
READING = {
    "metric": "each seed's deterministic evaluation return at the budget (10 episodes of tanh(mu))",
    "budget": 300_000,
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
    sweep = gym100k.get_config()  # Its tasks, arms, seeds, evaluation and precision: one protocol, two budgets.
    sweep.seeds_per_cell = 2
    sweep.overrides.num_steps = 300_000
    return sweep
