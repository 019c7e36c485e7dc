"""`train(config)`: sets a run up (or restores it) and runs its loop of acting, learning and evaluating.

Data flow: config -> `launch.training.resolve` (checked) -> `environments.make` (a training and
an evaluation environment per seed) -> `agents.make_agent` (K seeds) -> `RunState`
(restored from the latest checkpoint) -> `EnvironmentLoop.run` with this module's
hooks -> each seed's metrics (`launch.loggers`, in its own workdir) and the group's
checkpoints (`RunState.save`). See WORKSPACE.md for the workdir.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from typing import Any

import torch

import agents
import environments
from agents.config import AgentConfigError
from agents.core import Actor
from agents.learning import PolicyContractError
from agents.loop import ReplayMismatch
from environments import rendering
from launch.loggers import LogContext, RunLoggers
from launch.loggers.base import LoggerFailed
from launch.loggers.csv import ForeignMetricsFile
from launch.loggers.run_loggers import LoggerError
from launch.loggers.terminal import Progress, TerminalLogger
from launch.training import checkpoints, history, memory, resolve, threads
from launch.training.door import at_the_door
from launch.training.guard import FinitenessGuard, NonFiniteError
from launch.training.resolve import ConfigError
from launch.training.run_state import Clock, RunState, Schedule
from launch.training.signals import STOP_FILE, stop_on_signals
from launch.training.workdir_lock import WorkdirLock, WorkdirLocked

EVAL_SEED_OFFSET = 10_000  # The evaluation environment's seed is seed + this.
STOP_POLL = 100  # Steps between looks for the stop file.
GPU_GUARD_READ_EVERY = 100  # Updates a GPU run's guard checks on the device between reads (launch/training/guard.py).


class WorkdirVanished(RuntimeError):
    """The run's workdir was deleted while it trained."""


# What a user can get wrong: each is reported as one `error:` line.
USER_ERRORS = (
    ConfigError,
    checkpoints.CheckpointError,
    WorkdirLocked,
    NonFiniteError,
    WorkdirVanished,
    LoggerError,
    ForeignMetricsFile,
)


@dataclasses.dataclass
class Run:
    """A run set up and, where the workdir holds a checkpoint, restored."""

    state: RunState
    workdir: str
    seed_workdirs: list[str]  # Where each seed's metrics and config go (the workdir itself for one seed).
    evaluator: Actor
    resumed_from: str | None
    lock: WorkdirLock

    def close(self) -> None:
        for env in (*self.state.envs, *self.state.eval_envs):
            env.close()
        self.lock.release()


def _as_dict(config) -> dict[str, Any]:
    return config.to_dict() if hasattr(config, "to_dict") else dict(config)


def setup(config) -> Run:
    """Checks the config, locks the workdir, builds environments and agent, restores the latest checkpoint.

    Raises:
      ConfigError: a bad config, an unknown task, a workdir of another run or one that cannot be written.
      WorkdirLocked: another process trains in this workdir.
      checkpoints.CheckpointError: an unusable checkpoint in the workdir.
    """
    cfg = resolve.resolve_config(config)
    workdir = cfg["workdir"]
    group = checkpoints.group_of_seed_folder(workdir) if cfg["num_seeds"] == 1 else None
    if group is not None:  # Its checkpoints are the group's: a run of its own there would train beside it.
        raise ConfigError(
            f"{workdir} is a seed's folder of the group trained in {group}: resume the group there "
            f"(--config.workdir={group} with its seeds), or choose another --config.workdir."
        )
    fresh = not os.path.exists(workdir)  # Made by this setup: removed again if the run never starts.
    try:
        lock = WorkdirLock(workdir).acquire()
    except OSError as error:
        raise ConfigError(f"workdir {workdir} cannot be written ({error.strerror}).") from None
    try:
        ckpt_dir = checkpoints.checkpoint_dir(workdir)
        if os.path.lexists(ckpt_dir) and not os.path.isdir(ckpt_dir):  # Else found only at the first checkpoint.
            raise ConfigError(
                f"{ckpt_dir} is a file, not a folder, so no checkpoint could be written there: move it aside "
                "(or choose another --config.workdir)."
            )
        owned = checkpoints.outside_workdir(workdir)
        if owned:  # Writing or pruning there would touch another workdir's checkpoints, or any file it points at.
            raise ConfigError(
                f"{owned} resolves outside this run's workdir {workdir}: a run writes and prunes only checkpoints of "
                "its own; replace the link with a real folder or file (or choose another --config.workdir)."
            )
        checkpoints.remove_stale(ckpt_dir)
        with contextlib.suppress(FileNotFoundError):
            os.remove(os.path.join(workdir, STOP_FILE))  # A stop request of an earlier run.
        saved = resolve.read_config_json(workdir, warn=print)
        latest = None
        if checkpoints.list_checkpoints(ckpt_dir) or os.path.lexists(os.path.join(ckpt_dir, checkpoints.LATEST)):
            # On the CPU: RNG states and replay must be host tensors; modules copy to their device.
            latest = checkpoints.load(ckpt_dir, map_location="cpu")
        previous = saved if saved is not None else (checkpoints.saved_config(latest) if latest else None)
        if previous is not None:  # Unset agent fields keep the run's own values (a default may have changed).
            cfg = resolve.resolve_config({**_as_dict(config), "workdir": workdir}, saved=previous)
        # 0: the cores free now (launch/training/threads.py); config.json records the count the run took.
        asked, default = cfg["threads"], torch.get_num_threads()
        cfg["threads"] = threads.choose(asked, default)
        if asked == 0 and cfg["threads"] < default:
            print(
                f"threads: {cfg['threads']} of {default}, one for each core no other process held at the start "
                f"(--config.threads={default} takes them all).",
                flush=True,
            )
        for line in resolve.warnings(cfg, fresh=saved is None):
            print(line, flush=True)
        if saved is not None:
            resolve.check_same_run(saved, cfg, workdir)
        if latest is not None:
            try:
                resolve.check_same_run(checkpoints.saved_config(latest), cfg, latest["path"])
            except ConfigError as error:
                raise checkpoints.CheckpointError(str(error)) from None
        if previous is not None:
            kept = resolve.kept_from_saved(config, cfg)
            if kept:
                print(f"Resuming with the run's own {', '.join(kept)} (today's defaults differ).", flush=True)
            changed = resolve.inexact_changes(previous, cfg)
            if latest is not None and changed:
                print(
                    f"Resuming with {', '.join(changed)}: the run goes on, but not bit for bit as it would have "
                    "(floating-point sums round differently).",
                    flush=True,
                )
        if cfg["video_every"]:
            try:  # Before any environment imports MuJoCo's GL, and before any training.
                rendering.probe_backend()
            except RuntimeError as error:
                raise ConfigError(f"video_every={cfg['video_every']} needs off-screen rendering: {error}") from None
        envs, eval_envs = [], []
        try:
            kwargs = {"action_repeat": cfg["action_repeat"], "time_limit": cfg["time_limit"]}
            for seed in cfg["seeds"]:
                envs.append(environments.make(cfg["env"], seed=seed, **kwargs))
                before = memory.resident()
                eval_envs.append(environments.make(cfg["env"], seed=seed + EVAL_SEED_OFFSET, **kwargs))
                if len(envs) == 1:  # The first seed's sizes and cost tell whether the run fits, before the rest.
                    memory.check(cfg, envs[0], memory.resident() - before)
        except ValueError as error:
            raise ConfigError(str(error)) from None
        torch.set_num_threads(cfg["threads"])
        torch.manual_seed(cfg["seed"])
        try:
            agent = agents.make_agent(
                resolve.agent_config(cfg),
                envs[0],
                seeds=cfg["seeds"],
                start_steps=cfg["start_steps"],
                device=cfg["device"],
                precision=cfg["precision"],
                compile=cfg["compile"],
            )
        except (PolicyContractError, AgentConfigError) as error:
            raise ConfigError(f"agent.name={cfg['agent']['name']!r}: {error}") from None
        loop = agents.EnvironmentLoop(envs, agent)
        state = RunState(cfg, agent, envs, eval_envs, loop, Schedule.start(cfg), Clock())
        if latest is not None:
            done = int(latest["loop"]["total_steps"])
            if done > cfg["num_steps"]:  # Its config.json would say num_steps for a run that trained more.
                raise ConfigError(
                    f"{workdir} has trained {done} steps, more than num_steps={cfg['num_steps']}: pass "
                    f"--config.num_steps={done} or more to rerun or extend it, or choose another --config.workdir."
                )
            try:
                state.restore(latest)
            except ReplayMismatch as error:
                raise checkpoints.CheckpointError(f"{latest['path']}: {error}") from None
            reseeded = getattr(agent.learner, "reseeded", set())
            if reseeded:
                print(
                    f"Resuming on {cfg['device']} a run saved on another device: its {', '.join(sorted(reseeded))} "
                    "generators were re-seeded from their saved states (a GPU's cannot take a CPU's), so the "
                    "run goes on with other random draws than it would have had.",
                    flush=True,
                )
    except BaseException:
        lock.abandon() if fresh else lock.release()  # An unknown task leaves no empty workdir holding its lock.
        raise
    resumed = None if latest is None else latest["path"]
    return Run(state, workdir, resolve.seed_workdirs(cfg), agent.evaluation_actor(), resumed, lock)


def train(config) -> dict[str, Any]:
    """Trains the configured agent; resumes from the workdir's latest checkpoint if any.

    Returns:
      A summary: workdir, steps, episodes (per seed), the last checkpoint, the last evaluation (a row per
      seed), whether it was interrupted, and the run's wall time (carried over resumes).
    """
    callers = torch.get_num_threads()  # A run's `threads` is its own: an in-process caller gets its count back.
    try:
        run = setup(config)
        try:
            return _Trainer(run).train()
        finally:
            run.close()
    finally:
        torch.set_num_threads(callers)


class _Trainer:
    """The loop's hooks: logging, evaluation, videos, checkpoints, the guard and stopping on signals."""

    def __init__(self, run: Run):
        self.run = run
        self.state = run.state
        self.cfg = run.state.config
        step = self.state.loop.total_steps
        self.progress = Progress(self.cfg["num_steps"], step, self.cfg["progress"])
        resume_step = step if run.resumed_from is not None else None
        if resume_step is not None and "csv" in self.cfg["loggers"]:  # History lost between runs is said.
            episode = (self.cfg["time_limit"] or 1000) * self.cfg["action_repeat"]
            for line in history.gaps(self.cfg, run.seed_workdirs, step, episode, self.state.schedule.next_eval):
                self.progress.write(line)
        # The terminal shows the first seed's rows; every seed's go to its own files.
        self.logs = []
        try:
            for k, where in enumerate(run.seed_workdirs):
                context = LogContext(
                    where, resolve.seed_config(self.cfg, k), run.workdir, resume_step, self.progress.write
                )
                extra = [TerminalLogger(self.progress)] if k == 0 else []
                self.logs.append(RunLoggers(context, self.cfg["loggers"], extra))
        except BaseException:
            for logs in self.logs:
                logs.close()
            self.progress.close()
            raise
        learner = self.state.agent.learner
        # A GPU's metrics are read every GPU_GUARD_READ_EVERY updates (a read waits for the device).
        read_every = 1 if str(self.cfg["device"]) == "cpu" else GPU_GUARD_READ_EVERY
        self.guard = FinitenessGuard(
            getattr(learner, "tensors", list),
            self.progress.write,
            self.cfg["seeds"],
            read_every=read_every,
            saved=lambda: self.checkpoint,
        )
        self.stop_signal: str | None = None
        self.logger_failed: LoggerFailed | None = None  # A user logger that raised: the run stops with a checkpoint.
        # Each seed's latest evaluation row; a resumed run starts from what its eval.csv holds, so a
        # rerun of a finished run (zero steps to go) reports its evaluations, not none.
        self.last_eval: list[dict[str, Any]] = (
            history.saved_evaluations(run.seed_workdirs) if resume_step is not None else []
        )
        self.checkpoint: str | None = run.resumed_from
        self.saved_step = step if run.resumed_from is not None else None

    def train(self) -> dict[str, Any]:
        state, cfg = self.state, self.cfg
        resolve.write_config_json(self.run.workdir, cfg)
        for k, where in enumerate(self.run.seed_workdirs):
            if where != self.run.workdir:
                resolve.write_config_json(where, resolve.seed_config(cfg, k))
        if self.run.resumed_from is not None:
            self.progress.write(
                f"Resumed {self.run.workdir} from {self.run.resumed_from} at step {state.loop.total_steps}."
            )
        try:
            steps, saved = lambda: state.loop.total_steps, lambda: self.checkpoint
            with stop_on_signals(self._on_signal), at_the_door("training", steps, saved):
                step = state.loop.total_steps
                due = self.run.resumed_from is not None and 0 < step < cfg["num_steps"]
                if due and state.schedule.next_eval <= step:
                    self._evaluate(step)  # The evaluation a stop interrupted, at the step it was due.
                state.loop.run(
                    num_steps=cfg["num_steps"] - state.loop.total_steps,
                    on_step=self._on_step,
                    on_episode=self._on_episode,
                    should_stop=lambda: self.stop_signal is not None,
                )
            step = state.loop.total_steps
            unevaluated = not (self.last_eval and self.last_eval[0]["step"] >= step)
            if step >= cfg["num_steps"] and unevaluated and self.logger_failed is None:
                self._evaluate(step)  # The final policy is always evaluated, once (a rerun adds no row).
            if step != self.saved_step:
                self._save()
        finally:
            self.progress.close()
            for logs in self.logs:
                logs.close()
        if self.logger_failed is not None:
            failed = self.logger_failed
            raise LoggerError(
                f"{failed} writing its {failed.stream} row of step {failed.step}: the run stopped at step "
                f"{state.loop.total_steps} with its checkpoint {self.checkpoint} (that row is not in {failed.name!r}; "
                "the CSVs have it). Fix the logger or drop it from --config.loggers, and rerun to resume."
            )
        if self.stop_signal:
            print(f"Stopped by {self.stop_signal} at step {state.loop.total_steps}; checkpoint {self.checkpoint}.")
        return {
            "workdir": self.run.workdir,
            "steps": state.loop.total_steps,
            "episodes": state.loop.total_episodes,
            "checkpoint": self.checkpoint,
            "last_eval": self.last_eval,  # One row per seed (empty before the first evaluation).
            "interrupted": self.stop_signal is not None,
            "stopped_by": self.stop_signal,  # SIGINT, SIGTERM, the STOP file, or None.
            "wall_time": state.clock.elapsed(),  # The run's, carried over resumes.
        }

    def _on_signal(self, name: str) -> None:
        self.stop_signal = name

    def _on_step(self, step: int) -> None:
        self.guard.check_metrics(self.state.agent.metrics, step)
        if step % STOP_POLL == 0:
            self._check_workdirs()
            if os.path.exists(os.path.join(self.run.workdir, STOP_FILE)):
                self.stop_signal = STOP_FILE
        self.progress.step(step)
        schedule = self.state.schedule
        if step >= schedule.next_eval:
            self._evaluate(step)
        if self.cfg["video_every"] and step >= schedule.next_video:
            self._record_video(step)
            schedule.next_video = Schedule.after(step, self.cfg["video_every"])
        # Any step will do: the loop's state replays each episode in progress on resume.
        if step >= schedule.next_checkpoint:
            schedule.next_checkpoint = Schedule.after(step, self.cfg["checkpoint_every"])
            self._save()

    def _on_episode(self, result: dict[str, Any]) -> None:
        # Before `_on_step` of the same step (the loop's order), so a checkpoint there follows this
        # row; the guard goes first, so a non-finite metric never reaches a row.
        self.guard.check_metrics(self.state.agent.metrics, result["total_steps"], now=True)
        self._check_workdirs()  # A few stat calls an episode: no row is written into a deleted folder.
        k = result["seed"]
        metrics = {name: value[k] for name, value in self.state.agent.metrics.items()}
        self._write(
            self.logs[k]["train"],
            {
                "step": result["total_steps"],
                "episode": result["total_episodes"],
                "episode_return": result["episode_return"],
                "episode_length": result["episode_length"],
                **metrics,
                "steps_per_second": result["steps_per_second"],
                "wall_time": self.state.clock.elapsed(),
            },
        )

    def _write(self, stream, row: dict[str, Any]) -> None:
        """A row to one seed's stream; a user logger that raises stops the run at the next step, with a checkpoint."""
        try:
            stream.write(row)
        except LoggerFailed as error:
            self.logger_failed = self.logger_failed or error
            self.stop_signal = self.stop_signal or f"logger {error.name!r}"

    def _evaluate(self, step: int) -> None:
        envs = self.state.eval_envs
        before = [env.rng_state() for env in envs]
        with at_the_door("evaluation", lambda: step, lambda: self.checkpoint):
            stop = lambda: self.stop_signal is not None  # noqa: E731
            returns = agents.evaluate(envs, self.run.evaluator, self.cfg["eval_episodes"], should_stop=stop)
        if returns is None:  # Stopped: undone, so the checkpoint holds the state before it, and a resume redoes it.
            for env, rng in zip(envs, before):
                env.set_rng_state(rng)
            return
        self._check_workdirs()
        wall_time = self.state.clock.elapsed()
        self.last_eval = [history.evaluation_row(step, seed_returns, wall_time) for seed_returns in returns]
        for logs, row in zip(self.logs, self.last_eval):
            self._write(logs["eval"], row)
        self.state.schedule.next_eval = Schedule.after(step, self.cfg["eval_every"])

    def _check_workdirs(self) -> None:
        """Stops the run if its workdir (or a seed's) was deleted under it, or its lock taken from it."""
        for where in {self.run.workdir, *self.run.seed_workdirs}:
            if not os.path.exists(os.path.join(where, resolve.CONFIG_JSON)):
                raise WorkdirVanished(
                    f"{where} vanished while the run trained (deleted or moved?): its metrics and config are gone, "
                    f"so the run stops at step {self.state.loop.total_steps}. Start it again to rerun it."
                )
        for where in self.run.seed_workdirs:
            if "csv" in self.cfg["loggers"] and not os.path.exists(os.path.join(where, "metrics", "eval.csv")):
                raise WorkdirVanished(
                    f"{where}/metrics vanished while the run trained (deleted or moved?): the rows since would go "
                    f"nowhere, so the run stops at step {self.state.loop.total_steps}, no checkpoint written after it "
                    "went. Put metrics/ back and rerun to resume, or delete the workdir to start over."
                )
        self.run.lock.check()  # After the folders: a deleted workdir takes its lock file with it.

    def _save(self) -> None:
        step = self.state.loop.total_steps
        self._check_workdirs()  # Never a checkpoint beside metrics that are gone.
        self.guard.check_tensors(step)  # A bad state is never written.
        self.checkpoint = self.state.save(self.run.workdir)
        self.saved_step = step

    def _record_video(self, step: int) -> None:
        from launch.training import video

        height, width = self.cfg["video_size"]
        for k, (where, env) in enumerate(zip(self.run.seed_workdirs, self.state.eval_envs)):
            path = os.path.join(where, "videos", f"step-{step}.mp4")
            actor = self.state.agent.evaluation_actor(seed_index=k)
            try:
                video.record(env, actor, path, episodes=1, height=height, width=width)
            except Exception as error:  # noqa: BLE001 - a lost video must not cost the run.
                self.progress.write(f"warning: the video at step {step} failed ({error}); training goes on.")
                continue
            self.logs[k].write_video(path, step)
