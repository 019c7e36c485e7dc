"""The fields every training config has, with their defaults, and the presets.

A task config calls `make(env=..., name=..., variant=...)` and changes what differs.
The run's own fields are defined here; the agent sub-config is built from the agent
registry (`agents/registry.py`): every registered agent's fields, left None, which
means "the chosen agent's default" (each agent's config class is the one place its
fields and defaults live). So `--config.agent.<field>` works for any registered
agent's field, and `agent.name` picks the agent: `configs/walker.py:sac`.

Variants (the config parameter): an agent name (`sspg`, `sac`, ...) or a preset:
  official: SSPG exactly as the authors' code sets it (`ResearchSharedCode/
    Generalized-Maximum-Entropy-RL` at e0dc8af: main.py, sspg.py, model.py).
  paper: SSPG as the paper reads: section 6.1's closed-form entropy, eq. 14
    reparameterised, eq. 15 in the critic; N is not given in its text, so N = 1.
and every agent's own presets (its config class's `PRESETS`, `registry.presets()`).
"""

from __future__ import annotations

from ml_collections import config_dict

from agents import registry

# Every field the authors' code sets, as it sets it (written down by hand from their files).
OFFICIAL = {
    "start_steps": 10_000,  # main.py --start_steps
    "agent.name": "sspg",
    "agent.entropy_estimator": "gaussian",  # model.py entropy_batch: the pre-tanh Gaussian's.
    "agent.actor_gradient": "authors_code",  # sspg.py: -alpha H(s') - log_pi * min_q.data
    "agent.entropy_in_critic_target": True,  # sspg.py: next_q_value includes alpha * next_entropy
    "agent.mask_entropy_at_termination": False,  # ... outside the mask
    "agent.num_action_samples": 1,  # one policy.sample(next_state_batch)
    "agent.log_std_bound": "clamp",  # model.py: clamp(-20, 2)
    "agent.hidden": (256, 256),  # --hidden_size 256, two layers
    "agent.actor_lr": 3e-4,  # --lr for every optimizer
    "agent.critic_lr": 3e-4,
    "agent.batch_size": 256,
    "agent.gamma": 0.99,
    "agent.tau": 0.005,  # soft_update every update (--target_update_interval 1)
    "agent.alpha": 0.2,  # --alpha; 0.1 for Humanoid (HUMANOID_SSPG_ALPHA)
    "agent.tune_alpha": False,  # --automatic_entropy_tuning False
    "agent.replay_size": 1_000_000,
    "agent.min_replay": 257,  # updates once len(memory) > batch_size
    "agent.updates_per_step": 1.0,
    "agent.n_step": 1,
}
HUMANOID_SSPG_ALPHA = 0.1  # The authors' Humanoid setting, which the humanoid configs give both presets.
PAPER = {
    "agent.name": "sspg",
    "agent.entropy_estimator": "gaussian",  # section 6.1: 1/2 ln det(2 pi e Sigma)
    "agent.actor_gradient": "reparameterized",  # eq. 14
    "agent.entropy_in_critic_target": True,  # eq. 15
    "agent.mask_entropy_at_termination": False,  # eq. 7 shapes every transition's reward
    "agent.num_action_samples": 1,  # N: not given in the paper's text
    "agent.alpha": 0.2,  # fixed, as the authors' code runs it (0.1 for Humanoid)
    "agent.tune_alpha": False,
    "agent.min_replay": 257,  # Algorithm 1: updates once len(M) > batch_size, through the random phase too.
}
PRESETS = {"official": OFFICIAL, "paper": PAPER}


def presets() -> dict[str, dict]:
    """Every preset a variant may name: SSPG's above, and each agent's own."""
    return {**PRESETS, **registry.presets()}


def agent_config(name: str = registry.DEFAULT) -> config_dict.ConfigDict:
    """The agent sub-config: `name`, and every registered agent's fields as typed placeholders."""
    registry.config_class(name)  # A bad name fails here, with the list of agents.
    values = {"name": name}
    for field, kind in registry.all_fields().items():
        values[field] = config_dict.placeholder(kind)
    return config_dict.ConfigDict(values)


def make(env: str, name: str, variant: str = registry.DEFAULT, num_steps: int = 1_000_000) -> config_dict.ConfigDict:
    """A locked config for training on `env`.

    Args:
      env: a task name, e.g. `dmc:walker-walk` (see `python -m environments --list`).
      name: the config's name, used in the default workdir.
      variant: an agent name (`sspg`, `sac`) or a preset (`official`, `paper`); empty is the
        default agent (`agents.registry.DEFAULT`).
      num_steps: environment steps to train for.
    """
    variant = variant or registry.DEFAULT
    known = presets()
    if variant not in known and variant not in registry.AGENTS and not registry.is_path(variant):
        raise ValueError(
            f"Unknown config variant {variant!r}: expected an agent ({', '.join(registry.AGENTS)}) "
            f"or a preset ({', '.join(known)})."
        )
    preset = known.get(variant)
    config = config_dict.ConfigDict()
    config.name = name if variant == registry.DEFAULT else f"{name}-{variant}"  # The run's name: its default workdir's.
    config.env = env  # A task: `dmc:<domain>-<task>`, `gym:<EnvId>`, or `my_pkg.tasks:factory` from outside.
    config.seed = 0  # Seeds the task, the networks and every draw; the evaluation task gets seed + 10000.
    # Seeds as a batch axis: one process trains num_seeds independent seeds, seed .. seed+K-1
    # (or the `seeds` tuple), each written to <workdir>/seed<s>/; 1 is a single run in <workdir>.
    config.num_seeds = 1
    config.seeds = config_dict.placeholder(tuple)  # A group's seeds, e.g. (0, 1, 2); unset: seed .. seed+K-1.
    # The update's matmuls (agents/precision.py): unset is float32 (a resumed run keeps its own),
    # "bfloat16" where the machine has bfloat16 matmuls (refused where not), "auto" to take it where it has.
    config.precision = config_dict.placeholder(str)
    config.num_steps = num_steps  # Environment steps to train for (after action repeat).
    config.start_steps = 10_000  # Uniform random actions first, as the authors' code.
    config.action_repeat = 1  # Each agent action applied this many times; rewards summed.
    config.time_limit = config_dict.placeholder(int)  # Episode length override, agent steps.
    config.workdir = ""  # Empty: runs/<name>-<env>-seed<seed>-<time>.
    config.eval_every = 10_000  # Steps between deterministic evaluations (`tanh(mu)`) on a separate task.
    config.eval_episodes = 10  # Episodes an evaluation averages.
    config.checkpoint_every = 50_000  # Steps between checkpoints (any step: episodes in progress are replayed).
    config.keep_checkpoints = 2  # The newest kept: a corrupt one always has a complete predecessor.
    config.video_every = 0  # >0: an evaluation video every this many steps.
    config.video_size = (240, 320)  # (height, width) of training videos.
    config.device = "cpu"  # Where the update runs: "cpu", or "cuda" where a GPU is.
    # torch.set_num_threads; 0 (the default): one thread for each core free at the start (training/threads.py),
    # not torch's every core: on 2 cores, beside one CPU-bound process, torch's 2 threads ran at 0.52 of one
    # thread's rate, and alone at 1.42 (benchmarks/results/busy_threads.txt). config.json records the count.
    config.threads = 0
    # The update as one compiled graph (agents/compiled.py): 1.6x the eager update's speed on a 2-core CPU
    # (benchmarks/results/update_speed_graph.txt), after a compile at the first update; False runs it eagerly.
    config.compile = True
    config.progress = True  # A progress bar when stderr is a terminal.
    # Where each seed's rows go: names of launch/loggers/run_loggers.py:LOGGERS ("csv" always among them).
    config.loggers = ("csv", "tensorboard")
    # A label of the agent's variant, in plots and tables (`sspg:official`): the preset that set
    # its fields, or a name of yours (`--config.variant=my-ablation`); empty for an agent's defaults.
    config.variant = variant if preset else ""
    config.agent = agent_config(preset["agent.name"] if preset else variant)
    if preset:
        apply(config, preset)
    config.lock()
    return config


def apply(config: config_dict.ConfigDict, values: dict) -> None:
    """Sets dotted fields (`agent.alpha`) of `config`."""
    for key, value in values.items():
        *parents, leaf = key.split(".")
        target = config
        for part in parents:
            target = target[part]
        target[leaf] = value
