"""The one owner of a run's saved state: what a checkpoint holds and how it is put back.

A checkpoint holds the resolved config, the agent (its own `state_dict`: networks,
optimizers, replay, adders, counters, for every seed of the group), every RNG (torch,
CUDA, the evaluation environments), the loop (its counters and each training
environment's episode in progress, which it replays on restore), the schedule of
evaluations, checkpoints and videos, and the wall time so far: one file per group.
`RunState.save` writes it through `launch.training.checkpoints` (the file format);
`RunState.restore` puts all of it back.
"""

from __future__ import annotations

import dataclasses
import json
import time
from typing import Any

import torch

from agents.agent import Agent
from agents.loop import EnvironmentLoop
from launch.training import checkpoints


@dataclasses.dataclass
class Schedule:
    """The next step of each periodic job (0: never)."""

    next_eval: int
    next_checkpoint: int
    next_video: int

    @classmethod
    def start(cls, cfg: dict[str, Any]) -> Schedule:
        return cls(cfg["eval_every"], cfg["checkpoint_every"], cfg["video_every"])

    @staticmethod
    def after(step: int, every: int) -> int:
        """The first multiple of `every` after `step` (0 when `every` is 0)."""
        return (step // every + 1) * every if every else 0


class Clock:
    """Wall time of the run, carried over resumes."""

    def __init__(self, elapsed: float = 0.0):
        self._start = time.time() - elapsed

    def elapsed(self) -> float:
        return time.time() - self._start


@dataclasses.dataclass
class RunState:
    """Everything a resumed run needs to continue exactly where its checkpoint was written."""

    config: dict[str, Any]
    agent: Agent
    envs: list[Any]  # One training environment per seed.
    eval_envs: list[Any]  # One evaluation environment per seed.
    loop: EnvironmentLoop
    schedule: Schedule
    clock: Clock

    def state_dict(self) -> dict[str, Any]:
        rng = {"torch": torch.get_rng_state()}
        device = torch.device(self.config["device"])
        if device.type == "cuda":  # The run's own GPU's; a CPU run saves none (it may resume anywhere).
            rng["cuda_device"] = torch.cuda.get_rng_state(device)
        return {
            "config": json.dumps(self.config, sort_keys=True),
            "agent": self.agent.state_dict(),
            "rng": rng,
            "eval_env_rng": [env.rng_state() for env in self.eval_envs],
            "loop": self.loop.state_dict(),
            "schedule": dataclasses.asdict(self.schedule),
            "wall_time": self.clock.elapsed(),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Puts back what `state_dict` returned (a checkpoint loaded on the CPU)."""
        self.agent.load_state_dict(state["agent"])
        torch.set_rng_state(state["rng"]["torch"])
        device = torch.device(self.config["device"])
        if device.type == "cuda" and "cuda_device" in state["rng"]:
            torch.cuda.set_rng_state(state["rng"]["cuda_device"], device)
        # A CPU run resumed on a GPU (or back) starts the GPU's global generator afresh; the agents draw
        # from their own per-seed generators (their noise, below), never from it.
        for env, rng in zip(self.eval_envs, state["eval_env_rng"]):
            env.set_rng_state(rng)
        self.loop.load_state_dict(state["loop"])  # Replays each training environment's episode in progress.
        self.schedule = Schedule(**{k: int(v) for k, v in state["schedule"].items()})
        self.clock = Clock(float(state.get("wall_time", 0.0)))

    def save(self, workdir: str) -> str:
        """Writes a checkpoint at the current step; returns its path."""
        directory = checkpoints.checkpoint_dir(workdir)
        keep = self.config["keep_checkpoints"]
        return checkpoints.save(directory, self.loop.total_steps, self.state_dict(), keep=keep)
