"""The state-based DMC-100k benchmark and its temperature study: does SSPG match SAC on six dm_control tasks at 100k
steps, and how much of any difference is the temperature rule (the 2x2)?

    python launch/sweep.py --sweep=sweeps/dmc100k.py --dir=benchmarks/results/dmc100k

Arms: `sspg` (alpha learned from 1.0 toward -|A| on H(s')), `sspg-fixed` (alpha fixed at 0.2, the paper's and the
authors' setting), `sac` (alpha learned, as shipped) and `sac-fixed` (alpha fixed at 0.2); each arm's defaults, no
per-task tuning. Protocol: 5 seeds a cell trained as one group, 100k steps, the paper's Algorithm 1 (updates
through the random phase, pinned since the default moved to the field's), deterministic evaluation (`tanh(mu)`, 10
episodes) every 10k steps on a separate environment. Two cells at a time at one thread each
(`benchmarks/results/cell_layout.txt` chose that layout).

Precision: the first 19 cells ran in bfloat16 on a Xeon with AMX; later cells pin float32. A cell keeps the
precision it began in (`launch.sweeping.records.saved_precision`) and tables say which each row ran in. The
precision controls, on cartpole-swingup only (`exclude`): `sac-float32` (float32, compiled) and `sac-float32-eager`
(float32, `compile=False`), so precision and compilation are each read alone against the bfloat16 eager `sac`.
What the cells cost is their `cell.json`, tabled on the page.
"""

from ml_collections import config_dict

FIXED_ALPHA = {"agent": {"tune_alpha": False, "alpha": 0.2}}  # The authors' temperature (main.py --alpha).
CONTROLS = ("sac-float32", "sac-float32-eager")  # The precision controls, on cartpole-swingup.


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
        "Welch t interval; no claim over tasks"
    ),
}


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
    sweep.agents = ("sspg", "sspg-fixed", "sac", "sac-fixed", *CONTROLS)
    sweep.arms = {
        "sspg-fixed": {"config": "sspg", "overrides": FIXED_ALPHA},
        "sac-fixed": {"config": "sac", "overrides": FIXED_ALPHA},
        "sac-float32": {"config": "sac", "overrides": {"precision": "float32"}},  # The precision control.
        # The clean control: float32 and eager, so against `sac` (bfloat16, eager) only the precision differs,
        # and against `sac-float32` (compiled) only the compiled update.
        "sac-float32-eager": {"config": "sac", "overrides": {"precision": "float32", "compile": False}},
    }
    sweep.exclude = tuple((env, arm) for env in sweep.envs if env != "dmc:cartpole-swingup" for arm in CONTROLS)
    sweep.seeds = (0, 1, 2, 3, 4)
    # The 5 seeds of a cell train as one process: a group reproduces its single runs (tests/test_seed_axis.py).
    sweep.seeds_per_cell = 5
    sweep.overrides = {
        "num_steps": 100_000,
        "eval_every": 10_000,
        "eval_episodes": 10,
        "checkpoint_every": 10_000,
        "precision": "float32",  # For the cells still to run; a cell keeps the precision it began in.
        # The protocol these cells ran: updates from the first batch on, through the random phase (Algorithm 1),
        # pinned when the default moved to none before `start_steps` ends, so this study stays one study.
        "agent": {"min_replay": 256},
    }
    return sweep
