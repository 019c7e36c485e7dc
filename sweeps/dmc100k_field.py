"""DMC-100k under the field's protocol, in float32: SSPG against SAC on the six DMC-100k tasks as a user runs them,
no update before the 10k uniform-random steps end (the shipped default).

    python launch/sweep.py --sweep=sweeps/dmc100k_field.py --dir=benchmarks/results/dmc100k_field

Everything else is `sweeps/dmc100k.py`'s: 5 seeds a cell trained as one group, deterministic evaluation (`tanh(mu)`,
10 episodes) every 10k steps; arms `sspg` and `sac`, alpha learned as shipped; every cell float32 (the old study
ran most of its cells in bfloat16). Two cells at a time at one thread each.
"""

from sweeps import dmc100k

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
        "Welch t interval; over the six: holds where every task is ahead or comparable, fails where Holm's "
        "step-down over the six one-sided tests of 'behind' rejects one at 2.5%, not shown otherwise"
    ),
}


def get_config():
    sweep = dmc100k.get_config()
    sweep.agents = ("sspg", "sac")
    sweep.arms = {}
    sweep.exclude = ()
    del sweep.overrides["agent"]  # The shipped default: learning starts when the random phase ends.
    sweep.overrides.precision = "float32"
    return sweep
