"""A tiny run for tests and a first look: `python launch/run.py --config=configs/smoke.py`.

Short episodes and small networks, so a whole run takes seconds on a CPU.
"""

from configs import base


def get_config(variant: str = "sspg"):
    """The config; the optional parameter is an agent (`sspg`, `sac`) or a preset (`official`, `paper`)."""
    config = base.make(env="dmc:cartpole-swingup", name="smoke", variant=variant, num_steps=600)
    config.time_limit = 50
    config.start_steps = 100
    config.eval_every = 200
    config.eval_episodes = 2
    config.checkpoint_every = 200
    config.threads = 1
    config.compile = False  # Seconds-long runs: a compile would take longer than the run.
    config.agent.hidden = (32, 32)
    config.agent.batch_size = 32
    config.agent.min_replay = 32
    config.agent.replay_size = 10_000
    return config
