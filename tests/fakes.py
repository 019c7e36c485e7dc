"""Small fakes for tests: a tiny environment, a counting learner, a run's files, and the smoke config with overrides."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import pathlib

import dm_env
import numpy as np
from dm_env import specs

from agents.core import Learner


def fake_run(
    root: pathlib.Path, env: str, agent: str, seed: int, returns, every: int = 1000, variant: str = "", random=None
):
    """A run's workdir as `eval/` reads it: `config.json` and `metrics/eval.csv` with `returns` every `every` steps;
    with `random`, a train.csv whose episodes of those returns end within its random phase (`start_steps` 100)."""
    run = root / f"{agent}{variant}-{env.replace(':', '_')}-seed{seed}"
    (run / "metrics").mkdir(parents=True)
    config = {"env": env, "seed": seed, "agent": {"name": agent}, "variant": variant}
    if random is not None:
        config["start_steps"] = 100
        rows = "".join(f"{10 * (i + 1)},{i + 1},{r}\n" for i, r in enumerate(random))
        (run / "metrics" / "train.csv").write_text("step,episode,episode_return\n" + rows)
    (run / "config.json").write_text(json.dumps(config))
    with open(run / "metrics" / "eval.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["step", "eval_return_mean", "eval_return_std", "eval_episodes", "wall_time"])
        for i, r in enumerate(returns):
            writer.writerow([every * (i + 1), r, 0, 5, i])
    return run


class FakeEnvironment(dm_env.Environment):
    """Episodes of `episode_length` steps; observation `[episode, t, 0]`, reward `t`.

    Ends in a termination (discount 0) when `terminate`, else a time limit (discount 1).
    """

    def __init__(self, episode_length: int = 5, obs_dim: int = 3, action_dim: int = 2, terminate: bool = False):
        self._length = episode_length
        self._obs_dim = obs_dim
        self._action_dim = action_dim
        self._terminate = terminate
        self._episode = -1
        self._t = 0
        self.actions: list[np.ndarray] = []

    def _obs(self) -> np.ndarray:
        obs = np.zeros(self._obs_dim, np.float32)
        obs[0], obs[1] = self._episode, self._t
        return obs

    def reset(self) -> dm_env.TimeStep:
        self._episode += 1
        self._t = 0
        return dm_env.restart(self._obs())

    def step(self, action) -> dm_env.TimeStep:
        self.actions.append(np.asarray(action))
        self._t += 1
        reward = np.float32(self._t)
        if self._t >= self._length:
            discount = 0.0 if self._terminate else 1.0
            return dm_env.TimeStep(dm_env.StepType.LAST, reward, np.float32(discount), self._obs())
        return dm_env.transition(reward, self._obs(), np.float32(1.0))

    def rng_state(self) -> dict:
        return {"episode": self._episode}  # What decides the next reset's observations.

    def set_rng_state(self, state: dict) -> None:
        self._episode = state["episode"]

    def observation_spec(self):
        return specs.Array((self._obs_dim,), np.float32)

    def action_spec(self):
        return specs.BoundedArray((self._action_dim,), np.float32, -1.0, 1.0)


class CountingLearner(Learner):
    """Counts its steps instead of learning."""

    def __init__(self):
        self.steps = 0

    def step(self):
        self.steps += 1
        return {}

    def state_dict(self):
        return {"steps": self.steps}

    def load_state_dict(self, state):
        self.steps = state["steps"]


def smoke_config(tmp_path, variant: str = "sspg", **overrides):
    """The smoke config training into `tmp_path/run`, no progress bar, dotted overrides applied."""
    from configs import base, smoke

    config = smoke.get_config(variant)
    config.workdir = str(tmp_path / "run")
    config.progress = False
    base.apply(config, overrides)
    return config


def kill_at_checkpoint(cmd: list[str], workdir: str, step: int, timeout: float = 600) -> None:
    """Runs `cmd` (a training run into `workdir`) and SIGKILLs it once a checkpoint at `step` or later exists."""
    import os
    import signal
    import subprocess
    import time

    from launch.training import checkpoints

    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt_dir = os.path.join(workdir, "checkpoints")
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        found = checkpoints.list_checkpoints(ckpt_dir)
        if found and int(os.path.basename(found[-1])[5:-3]) >= step:
            proc.send_signal(signal.SIGKILL)
            break
        time.sleep(0.01)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"


def save_edited_checkpoint(state: dict, path) -> None:
    """Writes a checkpoint's `state` edited by a test as a whole, consistent file: its checksums recomputed,
    so what a test checks is the edit itself, not the damage a stale checksum would report."""
    import torch

    from launch.training import checkpoints

    state = {k: v for k, v in state.items() if k != checkpoints.CHECKSUMS}
    state[checkpoints.CHECKSUMS] = checkpoints.checksums(state)
    torch.save(state, path)


def smoke_run_with_a_checkpoint(root: str, workdir):
    """A long smoke run of `launch/run.py` in `workdir`, returned running once its first checkpoint exists."""
    import subprocess
    import sys
    import time

    from launch.training import checkpoints

    cmd = [sys.executable, os.path.join(root, "launch", "run.py"), "--config=configs/smoke.py"]
    cmd += [f"--config.workdir={workdir}", "--config.progress=False"]
    cmd += ["--config.num_steps=20000", "--config.checkpoint_every=200"]
    proc = subprocess.Popen(cmd, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while not checkpoints.list_checkpoints(os.path.join(str(workdir), "checkpoints")) and time.time() < deadline:
        time.sleep(0.2)
    return proc


class SerialRay:
    """What a sweep's driver asks of Ray, in this process: each cell runs at its `remote` call, one after another.

    For a test whose sweep is a step of its setup, not what it checks: no local Ray (seconds to start) and no
    worker processes (torch's import each).
    """

    def __init__(self, cpus: int = 2):
        self._cpus, self._results = cpus, {}

    def remote(self, fn):
        serial = self

        class _Task:
            def options(self, **_):
                return self

            def remote(self, *args):
                ref = object()
                try:
                    serial._results[ref] = (fn(*args), None)
                except Exception as error:  # noqa: BLE001 - raised at `get`, as Ray does.
                    serial._results[ref] = (None, error)
                return ref

        return _Task()

    def cluster_resources(self) -> dict:
        return {"CPU": self._cpus}

    def wait(self, refs, num_returns=1, timeout=None):
        return list(refs)[:num_returns], list(refs)[num_returns:]

    def get(self, ref):
        result, error = self._results.pop(ref)
        if error is not None:
            raise error
        return result


def sweep_serially(monkeypatch, *args: str) -> int:
    """`launch/sweep.py` with `args` run in this process, its cells one after another (`SerialRay`)."""
    import contextlib

    from launch import sweep

    monkeypatch.setattr(sweep, "_start_ray", lambda threads: contextlib.nullcontext(SerialRay()))
    return sweep_in_process(*args)


def sweep_in_process(*args: str) -> int:
    """`launch/sweep.py` with `args` run in this process (where a test has faked what it calls); its exit code."""
    import signal

    from absl import flags

    from launch import sweep

    handler = signal.getsignal(signal.SIGTERM)  # The driver takes SIGTERM for its cells; the test process gets it back.
    flags.FLAGS(["sweep.py", *args])
    try:
        return sweep.main(["sweep.py"])
    finally:
        flags.FLAGS.unparse_flags()
        signal.signal(signal.SIGTERM, handler)


@contextlib.contextmanager
def small_tmpfs(path: str, options: str):
    """A small tmpfs at `path` (root with mount rights only; the test is skipped otherwise)."""
    import subprocess

    import pytest

    os.makedirs(path, exist_ok=True)
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", path]).returncode:
        pytest.skip("needs root and mount to make a small tmpfs")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", path])


def checkpointed_run(tmp_path, steps: int = 400) -> pathlib.Path:
    """A smoke run of `steps` steps with a checkpoint and an evaluation every 200, in `tmp_path/run`."""
    from launch.training.train import train

    train(smoke_config(tmp_path, num_steps=steps, checkpoint_every=200, eval_every=200))
    return tmp_path / "run"
