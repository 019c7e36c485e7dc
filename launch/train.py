"""`train(config)`: builds the task and agent, trains, evaluates, logs, checkpoints, resumes.

Data flow: config -> `environments.make` (training and evaluation environments)
-> `agents.make_agent` -> `EnvironmentLoop` -> metrics and checkpoints in the
workdir. See WORKSPACE.md for the workdir layout.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import json
import os
import signal
import sys
import time
from typing import Any

import torch

import agents
import environments
from agents.actors import FeedForwardActor
from configs import base as config_base
from environments import rendering
from launch import checkpoints
from launch.metrics import Logger

# Fields a rerun in the same workdir may change; any other difference is another run.
RESUMABLE_CHANGES = ("num_steps", "progress", "threads", "device", "keep_checkpoints", "video_every", "video_size")
EVAL_SEED_OFFSET = 10_000  # The evaluation environment's seed is seed + this.


class ConfigError(ValueError):
    """A config that cannot be trained; the message names the field and the fix."""


@dataclasses.dataclass
class Run:
    """Everything a training run is made of, built and checked before any step."""

    config: dict[str, Any]
    workdir: str
    env: Any
    eval_env: Any
    agent: agents.agent.Agent
    evaluator: FeedForwardActor
    resume: dict[str, Any] | None


def resolve_agent_config(agent: dict[str, Any]) -> dict[str, Any]:
    """The agent sub-config with the chosen agent's defaults filled in, checked."""
    agent = dict(agent)
    name = agent.get("name")
    if name not in agents.AGENTS:
        raise ConfigError(f"Unknown agent.name {name!r}: expected one of {', '.join(agents.AGENTS)}.")
    defaults = agents.default_config(name)
    if name != "sspg":
        sspg_defaults = agents.default_config("sspg")
        changed = [k for k in config_base.SSPG_ONLY if agent.get(k) != sspg_defaults[k]]
        if changed:
            raise ConfigError(f"agent.{changed[0]} is an SSPG setting; agent.name={name!r} has no such field.")
        agent = {k: v for k, v in agent.items() if k in defaults}
    for key in config_base.AGENT_DEPENDENT:
        if agent.get(key) is None:
            agent[key] = defaults[key]
    hidden = agent["hidden"]
    if not isinstance(hidden, (list, tuple)) or not all(isinstance(h, int) and h > 0 for h in hidden):
        raise ConfigError(f"agent.hidden must be a tuple of positive layer sizes, e.g. (256, 256); got {hidden!r}.")
    agent["hidden"] = list(hidden)
    try:
        agents.make_config(agent)
    except (TypeError, ValueError) as error:
        raise ConfigError(str(error)) from None
    return agent


def resolve_config(config) -> dict[str, Any]:
    """The config as a plain dict with every default resolved and every value checked."""
    cfg = config.to_dict() if hasattr(config, "to_dict") else dict(config)
    cfg["agent"] = resolve_agent_config(cfg["agent"])
    for key in ("num_steps", "eval_every", "eval_episodes", "checkpoint_every"):
        if not isinstance(cfg[key], int) or cfg[key] <= 0:
            raise ConfigError(f"{key} must be a positive integer, got {cfg[key]!r} (--config.{key}=...).")
    if cfg["start_steps"] < 0:
        raise ConfigError(f"start_steps must be >= 0, got {cfg['start_steps']}.")
    agent = cfg["agent"]
    if agent["batch_size"] > agent["replay_size"]:
        raise ConfigError(
            f"agent.batch_size ({agent['batch_size']}) is larger than the replay capacity "
            f"agent.replay_size ({agent['replay_size']}): lower the first or raise the second."
        )
    if agent["batch_size"] <= 0 or agent["replay_size"] <= 1:
        raise ConfigError("agent.batch_size must be > 0 and agent.replay_size > 1.")
    if str(cfg["device"]).startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device={cfg['device']!r} but torch sees no CUDA device here; use --config.device=cpu.")
    if not cfg["workdir"]:
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        cfg["workdir"] = os.path.join("runs", f"{cfg['name']}-{cfg['env'].replace(':', '_')}-seed{cfg['seed']}-{stamp}")
    cfg["video_size"] = list(cfg["video_size"])
    return cfg


def _flat(cfg: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in cfg.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def _check_same_run(saved: dict[str, Any], cfg: dict[str, Any], where: str) -> None:
    saved, cfg = _flat(saved), _flat(cfg)
    for key in sorted(set(saved) | set(cfg)):
        if key in RESUMABLE_CHANGES or key == "workdir":
            continue
        if saved.get(key) != cfg.get(key):
            raise ConfigError(
                f"{where} holds another run's config ({key}: {saved.get(key)!r} there, {cfg.get(key)!r} now); "
                "choose another --config.workdir, or delete that one to start over."
            )


def setup(config) -> Run:
    """Checks the config, builds environments and agent, and loads the latest checkpoint.

    Raises:
      ConfigError: a bad config, unknown task or a workdir of another run.
      checkpoints.CheckpointError: an unusable checkpoint in the workdir.
    """
    cfg = resolve_config(config)
    workdir = cfg["workdir"]
    config_path = os.path.join(workdir, "config.json")
    if os.path.exists(config_path):
        with open(config_path) as f:
            _check_same_run(json.load(f), cfg, workdir)
    if cfg["video_every"]:
        try:  # Before any environment imports MuJoCo's GL, and before any training.
            rendering.probe_backend()
        except RuntimeError as error:
            raise ConfigError(f"video_every={cfg['video_every']} needs off-screen rendering: {error}") from None
    try:
        kwargs = {"action_repeat": cfg["action_repeat"], "time_limit": cfg["time_limit"]}
        env = environments.make(cfg["env"], seed=cfg["seed"], **kwargs)
        eval_env = environments.make(cfg["env"], seed=cfg["seed"] + EVAL_SEED_OFFSET, **kwargs)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    if cfg["threads"] > 0:
        torch.set_num_threads(cfg["threads"])
    torch.manual_seed(cfg["seed"])
    agent = agents.make_agent(cfg["agent"], env, seed=cfg["seed"], start_steps=cfg["start_steps"], device=cfg["device"])
    resume = None
    ckpt_dir = checkpoints.checkpoint_dir(workdir)
    if checkpoints.list_checkpoints(ckpt_dir) or os.path.lexists(os.path.join(ckpt_dir, checkpoints.LATEST)):
        # On the CPU: RNG states and replay must be host tensors; modules copy to their device.
        resume = checkpoints.load(ckpt_dir, map_location="cpu")
        try:
            _check_same_run(checkpoints.saved_config(resume), cfg, resume["path"])
        except ConfigError as error:
            raise checkpoints.CheckpointError(str(error)) from None
    evaluator = FeedForwardActor(agent.learner.policy, deterministic=True)
    return Run(cfg, workdir, env, eval_env, agent, evaluator, resume)


def _state(run: Run, loop: agents.EnvironmentLoop, schedule: dict[str, int]) -> dict[str, Any]:
    rng = {"torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        rng["cuda"] = torch.cuda.get_rng_state_all()
    return {
        "config": json.dumps(run.config, sort_keys=True),
        "agent": run.agent.state_dict(),
        "rng": rng,
        "env_rng": run.env.rng_state(),
        "eval_env_rng": run.eval_env.rng_state(),
        "loop": {"total_steps": loop.total_steps, "total_episodes": loop.total_episodes},
        "schedule": dict(schedule),
    }


def _restore(run: Run, loop: agents.EnvironmentLoop, state: dict[str, Any]) -> dict[str, int]:
    run.agent.load_state_dict(state["agent"])
    torch.set_rng_state(state["rng"]["torch"])
    if "cuda" in state["rng"] and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["rng"]["cuda"])
    run.env.set_rng_state(state["env_rng"])
    run.eval_env.set_rng_state(state["eval_env_rng"])
    loop.total_steps = int(state["loop"]["total_steps"])
    loop.total_episodes = int(state["loop"]["total_episodes"])
    return {k: int(v) for k, v in state["schedule"].items()}


@contextlib.contextmanager
def _stop_on_signals(flag: dict):
    """SIGINT and SIGTERM ask the run to stop at the next step (and checkpoint)."""

    def handler(signum, _frame):
        flag["signal"] = signal.Signals(signum).name

    if sys.platform == "win32" or not _in_main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _in_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def train(config) -> dict[str, Any]:
    """Trains the configured agent; resumes from the workdir's latest checkpoint if any.

    Returns:
      A summary: workdir, steps, episodes, the last evaluation, whether it was interrupted.
    """
    run = setup(config)
    cfg = run.config
    os.makedirs(run.workdir, exist_ok=True)
    with open(os.path.join(run.workdir, "config.json"), "w") as f:
        json.dump(cfg, f, indent=2, sort_keys=True)

    stop: dict[str, str] = {}
    schedule = {
        "next_eval": cfg["eval_every"],
        "next_checkpoint": cfg["checkpoint_every"],
        "next_video": cfg["video_every"],
    }
    last_eval: dict[str, Any] = {}

    def evaluate(step: int) -> None:
        returns = agents.evaluate(run.eval_env, run.evaluator, cfg["eval_episodes"])
        row = {
            "step": step,
            "eval_return_mean": float(returns.mean()),
            "eval_return_std": float(returns.std()),
            "eval_episodes": len(returns),
            "wall_time": time.time() - start,
        }
        logger.write_eval(row)
        last_eval.update(row)
        progress.eval(row)

    def on_step(step: int) -> None:
        progress.step(step)
        if step >= schedule["next_eval"]:
            evaluate(step)
            schedule["next_eval"] = _next_multiple(step, cfg["eval_every"])
        if cfg["video_every"] and step >= schedule["next_video"]:
            _record_video(run, step, progress)
            schedule["next_video"] = _next_multiple(step, cfg["video_every"])

    loop = agents.EnvironmentLoop(run.env, run.agent, on_step=on_step, should_stop=lambda: bool(stop))
    resume_step = None
    if run.resume is not None:
        schedule.update(_restore(run, loop, run.resume))
        resume_step = loop.total_steps
    logger = Logger(run.workdir, resume_step)
    progress = _Progress(cfg, initial=loop.total_steps)
    if resume_step is not None:
        progress.write(f"Resumed {run.workdir} from {run.resume['path']} at step {resume_step}.")
    start = time.time()
    with _stop_on_signals(stop):
        while loop.total_steps < cfg["num_steps"] and not stop:
            result = loop.run_episode(max_steps=cfg["num_steps"] - loop.total_steps)
            metrics = {k: float(v) for k, v in run.agent.metrics.items()}
            logger.write_train(
                {
                    "step": result["total_steps"],
                    "episode": result["total_episodes"],
                    "episode_return": result["episode_return"],
                    "episode_length": result["episode_length"],
                    "steps_per_second": result["steps_per_second"],
                    "wall_time": time.time() - start,
                    **metrics,
                }
            )
            progress.episode(result)
            # Checkpoints fall on episode ends, so a resumed run continues the same trajectory.
            if result["complete"] and loop.total_steps >= schedule["next_checkpoint"]:
                schedule["next_checkpoint"] = _next_multiple(loop.total_steps, cfg["checkpoint_every"])
                _save(run, loop, schedule)
    if loop.total_steps >= cfg["num_steps"] and schedule["next_eval"] - cfg["eval_every"] < loop.total_steps:
        evaluate(loop.total_steps)  # The final policy is always evaluated.
        schedule["next_eval"] = _next_multiple(loop.total_steps, cfg["eval_every"])
    path = _save(run, loop, schedule)
    progress.close()
    logger.close()
    if stop:
        print(f"Stopped by {stop['signal']} at step {loop.total_steps}; checkpoint {path}.", flush=True)
    for env in (run.env, run.eval_env):
        env.close()
    return {
        "workdir": run.workdir,
        "steps": loop.total_steps,
        "episodes": loop.total_episodes,
        "checkpoint": path,
        "last_eval": last_eval,
        "interrupted": bool(stop),
    }


def _next_multiple(step: int, every: int) -> int:
    return (step // every + 1) * every if every else 0


def _save(run: Run, loop, schedule) -> str:
    directory = checkpoints.checkpoint_dir(run.workdir)
    return checkpoints.save(
        directory, loop.total_steps, _state(run, loop, schedule), keep=run.config["keep_checkpoints"]
    )


def _record_video(run: Run, step: int, progress: _Progress) -> None:
    from launch import video

    height, width = run.config["video_size"]
    path = os.path.join(run.workdir, "videos", f"step-{step}.mp4")
    try:
        video.record(run.eval_env, run.evaluator, path, episodes=1, height=height, width=width)
    except Exception as error:  # noqa: BLE001 - a lost video must not cost the run.
        progress.write(f"warning: the video at step {step} failed ({error}); training goes on.")


class _Progress:
    """A tqdm bar on a terminal; one plain line per evaluation otherwise."""

    def __init__(self, cfg: dict[str, Any], initial: int):
        self._bar = None
        self._last: dict[str, str] = {}
        if cfg["progress"] and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=cfg["num_steps"], initial=initial, unit="step", dynamic_ncols=True, smoothing=0.05)

    def step(self, step: int) -> None:
        if self._bar is not None and step % 100 == 0:
            self._bar.update(step - self._bar.n)

    def episode(self, result: dict) -> None:
        self._last["ep"] = f"{result['episode_return']:.1f}"
        self._last["sps"] = f"{result['steps_per_second']:.0f}"
        if self._bar is not None:
            self._bar.set_postfix(self._last, refresh=False)

    def eval(self, row: dict) -> None:
        self._last["eval"] = f"{row['eval_return_mean']:.1f}"
        self.write(f"step {row['step']}: eval return {row['eval_return_mean']:.1f} ± {row['eval_return_std']:.1f}")
        if self._bar is not None:
            self._bar.set_postfix(self._last, refresh=False)

    def write(self, line: str) -> None:
        if self._bar is not None:
            self._bar.write(line)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
