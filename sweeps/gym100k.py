"""The paper's own claim at a budget a 2-core CPU can pay: SSPG against SAC on Gymnasium MuJoCo v5, 100k steps.

    python launch/sweep.py --sweep=sweeps/gym100k.py --dir=benchmarks/results/gym100k

The protocol of `sweeps/gym300k.py` at 100k steps, so it tests the claim early in training only:
Hopper, Walker2d, HalfCheetah and Ant v5; arms `sspg` (the default: alpha learned from 1.0 toward
-|A| on H(s')), `sspg-fixed` (alpha fixed at 0.2: the paper's and the authors' setting) and `sac`
(as shipped); seeds 0-4 trained as one group per cell (12 cells), float32 (every CPU and GPU has
it), one torch thread per cell, two cells at a time; deterministic evaluation (`tanh(mu)`, 10
episodes) every 10k steps on a separate environment, training-episode returns in train.csv beside
it. One table, one budget: 300k stays `sweeps/gym300k.py`'s, in its own folder.

What it costs. The estimate made before any cell ran: a five-seed float32 group trains about 140
seed-steps per second on both cores of the 2-core Xeon with the compiled update
(`benchmarks/results/throughput_float32.txt`, Walker2d-v5) and the update alone runs at 0.55x that
on one core (`update_speed`, 1 against 2 threads), so about 80 seed-steps per second a cell, 1.7 h
for 500k seed-steps, about 1.8 h with its evaluations. Measured: the first two cells (Hopper-v5
`sac` and `sspg-fixed`), two at a time, one thread each, on a 2-core Xeon with AMX (model 167),
took 4958 s and 4859 s on the run's clock (`run_seconds` in their `cell.json`), about 20 steps a
second a cell (100 seed-steps a second), 1.4 h a cell with its evaluations. On a 2-core AMD EPYC with
AVX2 only, the same way, Walker2d-v5 `sac` and `sspg-fixed` took 7177 s and 7122 s, about 14-15 steps a
second a cell, 2 h a cell (each cell's `cell.json` names the CPU it ran on). Ant-v5 is the slowest: its
`sac` and `sspg-fixed` cells there, resumed at steps 24900 and 26400, ran the rest in 6151 s and 6072 s,
about 12 steps a second a cell, 2.3 h a cell. The `sspg` cells there: Hopper-v5 and HalfCheetah-v5 from 0 in
6242 s and 6206 s (about 16 steps a second a cell); Walker2d-v5 and Ant-v5, resumed at steps 27000 and 22500,
ran the rest in 5176 s and 6595 s (about 14 and 12 steps a second). Two to four cells a session (two at a time).

Reacher-v5, Swimmer-v5 and Humanoid-v5 (the rest of the paper's Figure 1) joined later with the protocol
unchanged, `sspg-fixed` at alpha 0.2 on Humanoid too (the authors use 0.1 there: the page says so). Their
cost, measured from their first cells on the 2-core AMD EPYC (AVX-512), two at a time, one thread each:
Reacher-v5 `sspg` took 5650 s from 0 (about 18 steps a second a cell, 1.6 h; its `cell.json`); on a 2-core AMD
EPYC with AVX2 only, Reacher-v5 `sac` and `sspg-fixed` took 6894 s and 6971 s from 0 (about 14.5 steps a second
a cell, 1.9 h); Swimmer-v5 `sspg` and `sac` took 7062 s and 7080 s from 0 there (about 14 steps a second a
cell, 2 h), and Swimmer-v5 `sspg-fixed`, resumed at step 27800, ran the rest in 4850 s (about 15 steps a
second). A partial cell survives only on a machine kept to the next session: the partial Reacher-v5 `sac`
(34.8k) and Humanoid-v5 `sspg` (30.6k, and later about 37k) cells were lost to fresh machines. Humanoid-v5
two at a time would take about 3.7 h a cell (7.6 steps a second, below), more than a session. So a Humanoid
cell runs alone on both cores: on the AVX2 EPYC, `benchmarks/cell_layout.py --env gym:Humanoid-v5 --precision
float32` gives a five-seed Humanoid group
about 69 seed-steps a second on two threads in one process against 76 in all for two one-thread processes (1.09x,
two rounds; `benchmarks/results/cell_layout_humanoid.txt`), so one cell at two threads runs about 14 steps a
second, about 2 h: one cell a session, finished from 0 on a fresh machine, 5 seeds kept, at the cost of 9% of the
machine's throughput. Run each with `--threads=2 --max_concurrent=1`; its `cell.json` records
the threads. Measured: Humanoid-v5 `sspg`, alone at two threads from 0 on a fresh AVX2 EPYC, took 6819 s
(about 14.7 steps a second, 1.9 h with its evaluations), inside a session with an hour to spare; its `sac`,
the same way from 0 on the same machine, 6543 s (about 15.3 steps a second); its `sspg-fixed` ran across two
sessions on that machine, 40k steps in the first (niced beside a CI run for part of it) and the last 60k alone
from its 40k checkpoint in 4100 s (about 14.6 steps a second). So each Humanoid cell is one session's run,
started first thing, or two sessions' joined by resuming.
"""

from ml_collections import config_dict

FIXED_ALPHA = {"agent": {"tune_alpha": False, "alpha": 0.2}}  # The authors' temperature (main.py --alpha).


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
