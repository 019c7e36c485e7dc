"""A run's loggers, chosen by `config.loggers`: each built per seed, rows a resumed run writes again dropped.

`LOGGERS` maps a name of `config.loggers` to its class (`module:Class`, imported when used). CSV
and TensorBoard handle resume themselves (`HANDLES_RESUME`: the CSV drops rows past the
checkpoint, TensorBoard purges its events). Every other logger is wrapped in `SkipWritten`:
it remembers, per stream, the last step it passed on (`metrics/.<name>.written`), and a
resumed or restarted run, which repeats those steps exactly, passes none of them on again.
So a logger only appends, and each step reaches it once.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import Any

import import_paths
from launch.loggers.base import STREAMS, LogContext, Logger, LoggerFailed
from launch.loggers.csv import ForeignMetricsFile
from launch.loggers.dispatcher import Dispatcher

LOGGERS: dict[str, str] = {
    "csv": "launch.loggers.csv:CSVFiles",
    "tensorboard": "launch.loggers.tensorboard:TensorBoard",
    "jsonl": "launch.loggers.jsonl:JSONLines",
    "wandb": "launch.loggers.wandb:WandB",
}
REQUIRED = ("csv",)  # Tables, plots, sweeps and resume read the CSV files.


class LoggerError(ValueError):
    """A logger that cannot be found or started; the message names it and the fix."""


class _Owned(Logger):
    """A logger of the user's own (an import path): what it raises while writing becomes `LoggerFailed`, naming it,
    so the run stops with a checkpoint instead of dying with a traceback from inside it."""

    def __init__(self, name: str, logger: Logger):
        self._name, self._logger = name, logger
        self.HANDLES_RESUME = getattr(logger, "HANDLES_RESUME", False)

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        try:
            self._logger.write(stream, row)
        except Exception as error:  # noqa: BLE001 - whatever the user's logger raises: named, the run checkpoints.
            raise LoggerFailed(self._name, stream, int(row.get("step", -1)), error) from None

    def write_video(self, path: str, step: int) -> None:
        try:
            self._logger.write_video(path, step)
        except Exception as error:  # noqa: BLE001
            raise LoggerFailed(self._name, "video", step, error) from None

    def close(self) -> None:
        self._logger.close()


def logger_class(name: str) -> type[Logger]:
    """The class of a logger name: one of `LOGGERS`, or an import path `package.module:Class` of your own.

    An import path is resolved wherever the run is (the driver and every sweep cell alike), so a
    logger of your own needs no change under `launch/`.

    Raises:
      LoggerError: no such module or class, or not a `Logger`.
    """
    reference = LOGGERS.get(name, name)
    if not import_paths.is_import_path(reference):
        raise LoggerError(
            f"loggers: {name!r} is not a logger; the loggers are {', '.join(LOGGERS)}, or an import path "
            "'package.module:Class' of your own"
        )
    try:
        found = import_paths.resolve(reference, "loggers")
    except ImportError as error:
        raise LoggerError(str(error)) from None
    if not (isinstance(found, type) and issubclass(found, Logger)):
        raise LoggerError(f"loggers: {name!r} is not a Logger class (launch/loggers/base.py)")
    return found


def check_names(names: Sequence[str]) -> str | None:
    """What is wrong with `config.loggers`, in one line, or None."""
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        return f"loggers must be a tuple of names, e.g. ('csv', 'tensorboard'), got {names!r}"
    for name in names:
        try:
            logger_class(name)
        except LoggerError as error:
            return str(error)
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        return f"loggers must include {missing[0]!r} (tables, sweeps and resume read metrics/*.csv), got {tuple(names)}"
    if len(set(names)) != len(names):
        return f"loggers holds duplicates: {tuple(names)}"
    for name in names:
        needs = logger_class(name).requirement()
        if needs:
            return f"loggers: {name!r} needs a package that is not installed here: {needs}"
    return None


class SkipWritten(Logger):
    """Passes on only the rows past the last step it passed on before, per stream (kept in `path`)."""

    def __init__(self, logger: Logger, path: str):
        self._logger = logger
        self._path = path
        self._written: dict[str, int] = {}
        try:
            with open(path) as f:
                self._written = {k: int(v) for k, v in json.load(f).items()}
        except (OSError, ValueError, AttributeError):
            pass  # None yet, or unreadable: everything is new.

    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        step = int(row["step"])
        if step <= self._written.get(stream, -1):
            return
        self._logger.write(stream, row)
        self._written[stream] = step
        with open(self._path + ".tmp", "w") as f:
            json.dump(self._written, f)
        os.replace(self._path + ".tmp", self._path)

    def write_video(self, path: str, step: int) -> None:
        if step > self._written.get("video", -1):
            self._logger.write_video(path, step)
            self._written["video"] = step

    def close(self) -> None:
        self._logger.close()


class RunLoggers:
    """One seed's loggers behind the streams: `loggers["train"].write(row)`.

    Args:
      context: the seed's `LogContext`.
      names: `config.loggers`.
      extra: more loggers (e.g. the terminal display), given every row as they are.
    """

    def __init__(self, context: LogContext, names: Sequence[str], extra: Sequence[Logger] = ()):
        loggers: list[Logger] = []
        try:
            for name in names:
                cls = logger_class(name)
                try:
                    logger = cls(context)
                except ForeignMetricsFile:
                    raise  # Its own line names the file and the fix; "drop the logger" would lose the run's history.
                except Exception as error:  # noqa: BLE001 - a logger's own refusal, whatever it raises: one line.
                    reason = str(error).strip().splitlines()[0] if str(error).strip() else ""
                    raise LoggerError(
                        f"logger {name!r} could not start: {type(error).__name__}"
                        + (f": {reason}" if reason else "")
                        + " (drop it from --config.loggers to train without it)"
                    ) from None
                if name not in LOGGERS:  # The user's own: a failure while writing is named, not a traceback.
                    logger = _Owned(name, logger)
                if not getattr(logger, "HANDLES_RESUME", False):
                    logger = SkipWritten(logger, os.path.join(context.workdir, "metrics", f".{name}.written"))
                loggers.append(logger)
        except BaseException:
            for logger in loggers:
                logger.close()
            raise
        self._all = Dispatcher([*loggers, *extra])
        self.streams = {s: _Stream(self._all, s) for s in STREAMS}

    def __getitem__(self, stream: str) -> _Stream:
        return self.streams[stream]

    def write_video(self, path: str, step: int) -> None:
        self._all.write_video(path, step)

    def close(self) -> None:
        self._all.close()


class _Stream:
    """One stream of a seed's loggers: `write(row)`."""

    def __init__(self, logger: Logger, stream: str):
        self._logger, self._stream = logger, stream

    def write(self, row: Mapping[str, Any]) -> None:
        self._logger.write(self._stream, row)
