"""The fields every training config has, with their defaults.

A task config calls `make(env=..., name=...)` and changes what differs. The
agent sub-config holds the union of SSPG's and SAC's fields; `alpha`,
`tune_alpha` and `target_entropy` left at None take the chosen agent's own
default (SSPG: alpha 0.2 fixed; SAC: alpha learned from 1.0 toward -|A|).
"""

from __future__ import annotations

import dataclasses

from ml_collections import config_dict

from agents.sac import SACConfig
from agents.sspg import SSPGConfig

# Fields whose default depends on the agent: None means "the agent's default".
AGENT_DEPENDENT = ("alpha", "tune_alpha", "target_entropy")
SSPG_ONLY = tuple(
    sorted({f.name for f in dataclasses.fields(SSPGConfig)} - {f.name for f in dataclasses.fields(SACConfig)})
)


def agent_config(name: str = "sspg") -> config_dict.ConfigDict:
    """The agent sub-config: SSPG's fields and defaults, agent-dependent ones as placeholders."""
    values = dataclasses.asdict(SSPGConfig())
    values["name"] = name
    for key in AGENT_DEPENDENT:
        values[key] = config_dict.placeholder({"alpha": float, "tune_alpha": bool, "target_entropy": float}[key])
    return config_dict.ConfigDict(values)


def make(env: str, name: str, agent: str = "sspg", num_steps: int = 1_000_000) -> config_dict.ConfigDict:
    """A locked config for training `agent` on `env`.

    Args:
      env: a task name, e.g. `dmc:walker-walk` (see `python -m environments --list`).
      name: the config's name, used in the default workdir.
      agent: `sspg` or `sac`.
      num_steps: environment steps to train for.
    """
    config = config_dict.ConfigDict()
    config.name = name
    config.env = env
    config.seed = 0
    config.num_steps = num_steps
    config.start_steps = 10_000  # Uniform random actions first, as the authors' code.
    config.action_repeat = 1
    config.time_limit = config_dict.placeholder(int)  # Episode length override, agent steps.
    config.workdir = ""  # Empty: runs/<name>-<env>-seed<seed>-<time>.
    config.eval_every = 10_000
    config.eval_episodes = 10
    config.checkpoint_every = 50_000
    config.keep_checkpoints = 2
    config.video_every = 0  # >0: an evaluation video every this many steps.
    config.video_size = (240, 320)  # (height, width) of training videos.
    config.device = "cpu"
    config.threads = 0  # torch.set_num_threads; 0 keeps torch's default.
    config.progress = True  # A progress bar when stderr is a terminal.
    config.agent = agent_config(agent)
    config.lock()
    return config
