"""What every logger is: `write(stream, row)` for one seed's rows, `close()`, and the context it is built from.

A run has two streams, `train` (a row per episode) and `eval` (a row per evaluation); a row
is a dict of column to value with `step` in it, and its columns are whatever it holds (a
metric a learner adds is a new key, with no list to edit). A logger is built once per seed
of a run from a `LogContext`: that seed's workdir and config, and the step a resumed run
restarts from. It never has to know about resume: the rows a resumed (or restarted) run
writes again are dropped before they reach it (`launch.loggers.run_loggers`).
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

STREAMS = ("train", "eval")
# Counters, not measurements: in the CSV, never plotted as scalars.
INDEX_COLUMNS = ("step", "episode", "wall_time")


@dataclasses.dataclass(frozen=True)
class LogContext:
    """What a logger is built from, for one seed of a run.

    Attributes:
      workdir: the seed's folder (`<run>/seed<s>/` in a group, the run's own folder alone).
      config: the seed's resolved config, as its `config.json` holds it.
      group: the run's (or sweep cell's) workdir, shared by its seeds: a tracker's group.
      resume_step: the checkpoint's step when the run resumes, else None.
      warn: where a logger's warnings go (the terminal, or the cell's log).
    """

    workdir: str
    config: Mapping[str, Any]
    group: str
    resume_step: int | None = None
    warn: Callable[[str], None] = print


class LoggerFailed(RuntimeError):
    """A logger of the user's own raised while writing: the run stops with a checkpoint
    (`launch.training.train`) and names it."""

    def __init__(self, name: str, stream: str, step: int, error: BaseException):
        reason = str(error).strip().splitlines()[0] if str(error).strip() else ""
        self.name, self.stream, self.step = name, stream, step
        super().__init__(f"logger {name!r} raised {type(error).__name__}" + (f": {reason}" if reason else ""))


class Logger(abc.ABC):
    """Where one seed's rows go.

    A logger chosen by `config.loggers` is built as `Class(context)`; `requirement()` names what it
    needs that is not installed (one line, with the pip install), checked before a run starts.
    """

    @classmethod
    def requirement(cls) -> str | None:
        """None when the logger can run here; else what to install, e.g. "pip install <package>"."""
        return None

    @abc.abstractmethod
    def write(self, stream: str, row: Mapping[str, Any]) -> None:
        """Records one row of `stream` (keys are column names; `step` is always there)."""

    def write_video(self, path: str, step: int) -> None:  # noqa: B027 - optional, a no-op by default.
        """Told of an evaluation video written to `path` at `step` (`video_every`)."""

    def close(self) -> None:  # noqa: B027 - optional, a no-op by default.
        """Flushes and releases what the logger holds."""


def plain(value: Any) -> Any:
    """A Python number from a tensor or numpy scalar; other values unchanged."""
    if hasattr(value, "item"):
        value = value.item()
    return value


def scalars(row: Mapping[str, Any]) -> dict[str, float]:
    """The row's measurements as floats: numeric columns but the counters."""
    out = {}
    for key, value in row.items():
        value = plain(value)
        if key not in INDEX_COLUMNS and isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = float(value)
    return out
