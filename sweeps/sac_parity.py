"""Is our SAC a good SAC? Each difference from the field's SAC alone, on Hopper-v5, at gym100k's protocol.

    python launch/sweep.py --sweep=sweeps/sac_parity.py --dir=benchmarks/results/sac_parity

Every cell is `sweeps/gym100k.py`'s protocol unchanged, so `sac` on Hopper-v5 is gym100k's committed cell and each
arm here is one change from it:

- `sac-no-warmup-updates`: no update before 10k steps (`agent.min_replay=10000`), as SB3's `learning_starts`,
  jaxrl and (at 5k) CleanRL; gym100k's protocol updates from step 256, through the random phase.
- `sac-half-entropy`: target entropy -|A|/2 (`agent.target_entropy_scale=0.5`), as jaxrl.
- `sac-torch-init`: PyTorch's default `nn.Linear` initialisation (`agent.init='torch'`), as SB3 and CleanRL.
- `sac` on Hopper-v4, to set beside SimbaV2's v4 figure without the version in between.
- On Walker2d-v5, the arms that came out ahead of `sac` on Hopper-v5 (`CONFIRM`), before anything is recommended
  from one task; `sac` on Walker2d-v5 is gym100k's committed cell.

The peer, Stable-Baselines3's SAC on the same protocol (`sb3-sac`, Hopper-v5 and Walker2d-v5), is written into the
same folder by `benchmarks/sb3_sac_cells.py`. The page reads the results.
"""

from ml_collections import config_dict

from sweeps.gym100k import get_config as gym100k  # Its protocol is this study's, by construction.

ARMS = {
    "sac-no-warmup-updates": {"config": "sac", "overrides": {"agent": {"min_replay": 10_000}}},
    "sac-half-entropy": {"config": "sac", "overrides": {"agent": {"target_entropy_scale": 0.5}}},
    "sac-torch-init": {"config": "sac", "overrides": {"agent": {"init": "torch"}}},
}


PEERS = ("sb3-sac",)  # Written beside the cells by benchmarks/sb3_sac_cells.py, read by the page.
# Run on Walker2d-v5 too: the arms ahead of `sac` on Hopper-v5 (a finding needs a second task before it is a cause).
CONFIRM = ("sac-no-warmup-updates",)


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
    sweep = config_dict.ConfigDict()
    protocol = gym100k()
    sweep.base = protocol.base  # As gym100k: every Gym config is base.make with its env.
    sweep.envs = ("gym:Hopper-v5", "gym:Hopper-v4", "gym:Walker2d-v5")
    sweep.agents = (*ARMS, "sac")
    sweep.arms = ARMS
    # sac on Hopper-v5 and Walker2d-v5 is gym100k's cell; on v4 only sac runs; on Walker2d-v5 the arms to confirm.
    sweep.exclude = (
        ("gym:Hopper-v5", "sac"),
        ("gym:Walker2d-v5", "sac"),
        *(("gym:Hopper-v4", arm) for arm in ARMS),
        *(("gym:Walker2d-v5", arm) for arm in ARMS if arm not in CONFIRM),
    )
    sweep.seeds = (0, 1, 2, 3, 4)
    sweep.seeds_per_cell = 5
    sweep.overrides = protocol.overrides.to_dict()  # gym100k's, unchanged.
    return sweep
