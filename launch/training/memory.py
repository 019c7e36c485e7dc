"""Whether a run fits in this machine's memory, asked before its seeds' environments, networks and replay are built.

A seed costs its two environments (measured: the evaluation environment's growth of this process's
resident memory, built right after the first training one), its networks with their gradients, Adam
moments and target copies (counted from the sizes), and its replay lane (`ReplayBuffer.bytes_for`).
Without the check a large `num_seeds` allocates until the kernel's OOM killer takes the process, and
whatever else was running beside it.
"""

from __future__ import annotations

import os
from typing import Any

from launch.training.resolve import ConfigError

MIN_ENV_BYTES = 256 * 1024  # An environment's floor, where the measured growth is lost in the allocator's slack.
COPIES = 5  # Of each network parameter: itself, its gradient, two Adam moments, and a target (critics; the rest slack).


def available() -> int | None:
    """Bytes the kernel says a new process could still take (MemAvailable), or None where it does not say."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def resident() -> int:
    """This process's resident memory in bytes (0 where the system does not say)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def network_bytes(agent: dict[str, Any], obs: int, act: int) -> int:
    """The policy's and the critics' parameters of one seed, times `COPIES`, in float32 bytes."""
    hidden = list(agent.get("hidden") or (256, 256))

    def mlp(sizes: list[int]) -> int:
        return sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:]))

    critics = int(agent.get("num_critics") or 2) * mlp([obs + act, *hidden, 1])
    return 4 * COPIES * (mlp([obs, *hidden, 2 * act]) + critics)


def check(cfg: dict[str, Any], env, env_bytes: int) -> None:
    """Refuses a run whose seeds would not fit in this machine's memory, before the rest of them are built.

    Args:
      cfg: the resolved config.
      env: the first seed's training environment (its sizes).
      env_bytes: what one environment was measured to take.

    Raises:
      ConfigError: naming what the run needs, what is free, and the fix.
    """
    from agents.replay import ReplayBuffer

    filled = cfg["num_steps"] + cfg["num_steps"] // 2 + 2  # Slots a run fills: its steps and episodes' last ones.
    obs, act = env.observation_spec().shape[0], env.action_spec().shape[0]
    seeds = cfg["num_seeds"]
    replay = ReplayBuffer.bytes_for(cfg["agent"]["replay_size"], obs, act, seeds, filled=filled)
    per_seed = 2 * max(env_bytes, MIN_ENV_BYTES) + network_bytes(cfg["agent"], obs, act)
    need = replay + seeds * per_seed
    free = available()
    if free is not None and need > 0.9 * free:
        raise ConfigError(
            f"num_seeds={seeds} needs about {need / 2**30:.1f} GiB ({replay / 2**30:.1f} GiB of replay for "
            f"{cfg['num_steps']} steps with agent.replay_size={cfg['agent']['replay_size']}, and "
            f"{per_seed / 2**20:.1f} MiB a seed for its two environments and networks), more than the "
            f"{free / 2**30:.1f} GiB this machine has free: train fewer seeds per process (or lower agent.replay_size)."
        )
